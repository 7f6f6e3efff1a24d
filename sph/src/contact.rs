//! Penalty contact of the particles with the rigid walls ([`crate::walls::ContactLaw`]),
//! added to the accelerations of one stage, with a cached clearance that skips the signed
//! distance of a fixed wall while a particle cannot have reached it, and the check that no
//! particle has gone through a wall.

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

/// The walls' penalty forces on particles at `x` moving at `v` at time `t`, added to
/// `rates[a].acc` (`F / m_a`); `forces` gets each particle's normal force per wall
/// (`walls.len()` per particle). Returns the deepest penetration and its particle (the
/// lowest index among equals, so the answer does not depend on the thread count).
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_contact(
    walls: &[Wall],
    law: ContactLaw,
    x: &[Vec2],
    v: &[Vec2],
    mass: &[f64],
    t: f64,
    rates: &mut [Rate],
    forces: &mut [f64],
    clearance: &mut [Clearance],
) -> Option<(f64, usize)> {
    let nw = walls.len();
    if nw == 0 {
        return None;
    }
    rates
        .par_iter_mut()
        .zip(forces.par_chunks_mut(nw))
        .zip(clearance.par_chunks_mut(nw))
        .enumerate()
        .with_min_len(512)
        .map(|(a, ((rate, force), clear))| {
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
                if let Some((f, fn_)) = law.force(&prox, v[a]) {
                    let inv_m = 1.0 / mass[a];
                    rate.acc[0] += f[0] * inv_m;
                    rate.acc[1] += f[1] * inv_m;
                    force[w] = fn_;
                }
            }
            worst
        })
        .reduce(
            || None,
            |p, q| match (p, q) {
                (Some(a), Some(b)) => Some(if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a }),
                (a, None) => a,
                (None, b) => b,
            },
        )
}

/// [`wall_contact`] with the penetration check of a step: a particle centre more than
/// `spacing/2` inside a wall is a failure.
#[allow(clippy::too_many_arguments)]
pub(crate) fn apply_contact(
    walls: &[Wall],
    law: ContactLaw,
    spacing: f64,
    x: &[Vec2],
    v: &[Vec2],
    mass: &[f64],
    t: f64,
    rates: &mut [Rate],
    forces: &mut [f64],
    clearance: &mut [Clearance],
) -> Result<(), Failure> {
    let worst = wall_contact(walls, law, x, v, mass, t, rates, forces, clearance);
    if let Some((d, a)) = worst
        && d > 0.5 * spacing
    {
        return Err(Failure {
            reason: format!(
                "particle {a} is {d:.4} mm inside a wall (tolerance {:.4} mm) at t = {t:.6e} s",
                0.5 * spacing
            ),
        });
    }
    Ok(())
}
