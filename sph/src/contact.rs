//! Penalty contact of the particles with the rigid walls ([`crate::walls::ContactLaw`]) and
//! its Coulomb friction ([`crate::coulomb_friction`]), added to the accelerations of one stage, with a cached clearance that skips the signed
//! distance of a fixed wall while a particle cannot have reached it, and the check that no
//! particle has gone through a wall.

use crate::coulomb_friction::coulomb;
use crate::rates::Rate;
use crate::simulation::Failure;
use crate::walls::{ContactLaw, Wall};
use ecap_scene::Vec2;
use ecap_scene::vec2::norm;
use rayon::prelude::*;

/// Cached clearance from a fixed wall: the query point and the distance the particle may
/// move from it before it can touch the wall (the signed distance is 1-Lipschitz).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Clearance {
    at: Vec2,
    free: f64,
}

impl Clearance {
    /// No clearance known: the next query evaluates the wall.
    pub const UNKNOWN: Clearance = Clearance { at: [f64::INFINITY; 2], free: 0.0 };
}

/// Particles per partial sum of the contact's work rate and stored energy.
const CHUNK: usize = 512;

/// What the walls' contact did at one evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ContactSums {
    /// The deepest penetration and its particle (the lowest index among equals).
    pub worst: Option<(f64, usize)>,
    /// Rate of work of the particles on the contact, `sum f_n (v - u_wall) . n`, N mm/mm/s.
    pub power: f64,
    /// Energy stored in the springs, `sum k delta²/2`, N mm/mm.
    pub spring: f64,
    /// Rate of work of the particles on the friction, `-sum f_t (v - u_wall) . t`, N mm/mm/s
    /// (0 without friction).
    pub friction: f64,
}

/// The deeper of two penetrations, the lower index among equals.
fn deeper(p: Option<(f64, usize)>, q: Option<(f64, usize)>) -> Option<(f64, usize)> {
    match (p, q) {
        (Some(a), Some(b)) => Some(if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a }),
        (a, None) => a,
        (None, b) => b,
    }
}

/// The walls' penalty forces on particles at `x` moving at `v` at time `t`, added to
/// `rates[a].acc` (`F / m_a`), with the Coulomb friction of the walls `w` with
/// `friction[w] != 0` (`friction` one coefficient per wall, or empty: frictionless) over a
/// step `dt`; `forces` gets each particle's normal force per wall (`walls.len()` per
/// particle). Returns the deepest penetration and the contact's work rates and stored
/// energy, summed in chunks of particles added in chunk order (the answer does not depend
/// on the thread count).
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_contact(
    walls: &[Wall],
    law: ContactLaw,
    friction: &[f64],
    dt: f64,
    x: &[Vec2],
    v: &[Vec2],
    mass: &[f64],
    t: f64,
    rates: &mut [Rate],
    forces: &mut [f64],
    clearance: &mut [Clearance],
) -> ContactSums {
    let nw = walls.len();
    if nw == 0 {
        return ContactSums::default();
    }
    let parts: Vec<ContactSums> = rates
        .par_chunks_mut(CHUNK)
        .zip(forces.par_chunks_mut(CHUNK * nw))
        .zip(clearance.par_chunks_mut(CHUNK * nw))
        .enumerate()
        .map(|(k, ((rates, forces), clearance))| {
            let mut sums = ContactSums::default();
            for (i, ((rate, force), clear)) in
                rates.iter_mut().zip(forces.chunks_mut(nw)).zip(clearance.chunks_mut(nw)).enumerate()
            {
                let a = k * CHUNK + i;
                let mut worst: Option<(f64, usize)> = None;
                for (w, wall) in walls.iter().enumerate() {
                    force[w] = 0.0;
                    let p = x[a];
                    if wall.is_fixed() {
                        let c = &clear[w];
                        if norm([p[0] - c.at[0], p[1] - c.at[1]]) < c.free {
                            continue;
                        }
                    }
                    let prox = wall.proximity(p, t);
                    if wall.is_fixed() {
                        clear[w] = Clearance { at: p, free: -(prox.distance + law.offset) };
                    }
                    if worst.is_none_or(|(d, _)| prox.distance > d) {
                        worst = Some((prox.distance, a));
                    }
                    if let Some(touch) = law.touch(&prox, v[a]) {
                        // Friction from the acceleration before this wall's forces (skipped,
                        // not multiplied by zero, when frictionless).
                        let mu = friction.get(w).copied().unwrap_or(0.0);
                        let slip = (mu != 0.0).then(|| {
                            let u = prox.velocity;
                            let rel = [v[a][0] - u[0], v[a][1] - u[1]];
                            coulomb(mu, touch.normal_force, prox.normal, rel, rate.acc, mass[a], dt)
                        });
                        let f = touch.force;
                        let inv_m = 1.0 / mass[a];
                        rate.acc[0] += f[0] * inv_m;
                        rate.acc[1] += f[1] * inv_m;
                        if let Some(s) = slip {
                            rate.acc[0] += s.force[0] * inv_m;
                            rate.acc[1] += s.force[1] * inv_m;
                            sums.friction += s.power;
                        }
                        force[w] = touch.normal_force;
                        sums.power += touch.normal_force * touch.approach;
                        sums.spring += law.spring_energy(touch.penetration);
                    }
                }
                sums.worst = deeper(sums.worst, worst);
            }
            sums
        })
        .collect();
    parts.into_iter().fold(ContactSums::default(), |acc, p| ContactSums {
        worst: deeper(acc.worst, p.worst),
        power: acc.power + p.power,
        spring: acc.spring + p.spring,
        friction: acc.friction + p.friction,
    })
}

/// [`wall_contact`] with the penetration check of a step: a particle centre more than
/// `spacing/2` inside a wall is a failure. Returns the contact's work rates and stored
/// energy.
#[allow(clippy::too_many_arguments)]
pub(crate) fn apply_contact(
    walls: &[Wall],
    law: ContactLaw,
    friction: &[f64],
    dt: f64,
    spacing: f64,
    x: &[Vec2],
    v: &[Vec2],
    mass: &[f64],
    t: f64,
    rates: &mut [Rate],
    forces: &mut [f64],
    clearance: &mut [Clearance],
) -> Result<ContactSums, Failure> {
    let sums = wall_contact(walls, law, friction, dt, x, v, mass, t, rates, forces, clearance);
    if let Some((d, a)) = sums.worst
        && d > 0.5 * spacing
    {
        return Err(Failure {
            reason: format!(
                "particle {a} is {d:.4} mm inside a wall (tolerance {:.4} mm) at t = {t:.6e} s",
                0.5 * spacing
            ),
        });
    }
    Ok(sums)
}
