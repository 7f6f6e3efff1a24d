//! Rigid walls the body presses against: the analytic ECAP die and flat plates (the piston,
//! the platens of the compression test), with a penalty contact (SPEC §2) and, per wall,
//! Coulomb friction ([`crate::coulomb_friction`]).
//!
//! A particle represents a `dx x dx` cell, so its material surface lies `dx/2` from its
//! centre; contact starts when the centre comes within `dx/2` of the wall. With the
//! penetration `delta = d + dx/2` (`d` the signed distance, negative on the body side)
//! the force per unit thickness on the particle is
//! `F = -(k delta + c v_n) n`, clipped to be repulsive, with `k = kappa (K + 4G/3)`
//! (the material's own P-wave stiffness over a cell, `kappa` = `contact_stiffness`) and
//! `c = 2 zeta sqrt(k m)` a dashpot at damping ratio `zeta` on the normal approach speed.

use ecap_scene::{Die, Vec2};

pub use ecap_scene::Motion;

/// A rigid wall.
#[derive(Clone, Debug)]
pub enum Wall {
    /// The fixed ECAP die (signed distance from `Die::query`).
    Die(Die),
    /// A flat plate: the half-plane beyond `point` along `normal` (unit, pointing from the
    /// body into the plate), moving towards the body (along `-normal`) by `motion`.
    Plate {
        /// A point of the plate's face at `t = 0`, mm.
        point: Vec2,
        /// Unit normal from the body into the plate.
        normal: Vec2,
        /// Motion of the plate towards the body.
        motion: Motion,
    },
    /// A flat plate like [`Wall::Plate`] whose face also slides along itself (a belt): the
    /// same half-plane, the same motion along its normal, and a surface velocity along
    /// `tangent` by `slide`. Only friction sees the slide (the geometry is the plate's), so
    /// with both motions accelerating it puts a body at rest on it in a uniformly
    /// accelerated frame: the friction tests' inclined plane by the equivalence principle.
    /// Its wall work counts the normal motion only (the slide's work against friction is
    /// not in [`Wall::travel`]'s account).
    SlidingPlate {
        /// A point of the plate's face at `t = 0`, mm.
        point: Vec2,
        /// Unit normal from the body into the plate.
        normal: Vec2,
        /// Motion of the plate towards the body.
        motion: Motion,
        /// Unit tangent of the face the slide moves along.
        tangent: Vec2,
        /// Motion of the face along `tangent`.
        slide: Motion,
    },
}

/// Where a particle is relative to a wall at some time.
#[derive(Clone, Copy, Debug)]
pub struct Proximity {
    /// Signed distance of the particle centre, negative on the body side, mm.
    pub distance: f64,
    /// Unit normal from the body into the wall.
    pub normal: Vec2,
    /// Wall velocity, mm/s.
    pub velocity: Vec2,
}

impl Wall {
    /// Signed distance, normal and wall velocity at point `p`, time `t`.
    #[inline]
    pub fn proximity(&self, p: Vec2, t: f64) -> Proximity {
        match self {
            Wall::Die(die) => {
                let q = die.query(p);
                Proximity { distance: q.distance, normal: q.normal, velocity: [0.0, 0.0] }
            }
            Wall::Plate { point, normal, motion } => {
                let s = motion.travel(t);
                let face = [point[0] - s * normal[0], point[1] - s * normal[1]];
                let d = (p[0] - face[0]) * normal[0] + (p[1] - face[1]) * normal[1];
                let u = motion.velocity(t);
                Proximity { distance: d, normal: *normal, velocity: [-u * normal[0], -u * normal[1]] }
            }
            Wall::SlidingPlate { point, normal, motion, tangent, slide } => {
                let s = motion.travel(t);
                let face = [point[0] - s * normal[0], point[1] - s * normal[1]];
                let d = (p[0] - face[0]) * normal[0] + (p[1] - face[1]) * normal[1];
                let (u, w) = (motion.velocity(t), slide.velocity(t));
                let velocity = [-u * normal[0] + w * tangent[0], -u * normal[1] + w * tangent[1]];
                Proximity { distance: d, normal: *normal, velocity }
            }
        }
    }

    /// Whether the wall moves (a fixed wall's proximity can be cached between queries).
    pub fn is_fixed(&self) -> bool {
        match self {
            Wall::Die(_) => true,
            Wall::Plate { motion, .. } | Wall::SlidingPlate { motion, .. } => motion.speed == 0.0,
        }
    }

    /// Wall travel at time `t` along its motion, mm (0 for the die).
    pub fn travel(&self, t: f64) -> f64 {
        match self {
            Wall::Die(_) => 0.0,
            Wall::Plate { motion, .. } | Wall::SlidingPlate { motion, .. } => motion.travel(t),
        }
    }

    /// Wall speed at time `t` towards the body, mm/s.
    pub fn speed(&self, t: f64) -> f64 {
        match self {
            Wall::Die(_) => 0.0,
            Wall::Plate { motion, .. } | Wall::SlidingPlate { motion, .. } => motion.velocity(t),
        }
    }
}

/// Penalty contact parameters.
#[derive(Clone, Copy, Debug)]
pub struct ContactLaw {
    /// Contact offset: half the particle spacing, mm.
    pub offset: f64,
    /// Penalty stiffness per particle, N/mm per mm.
    pub stiffness: f64,
    /// Dashpot coefficient per particle, N s/mm².
    pub damping: f64,
}

/// Damping ratio of the contact dashpot (0.5: removes the contact bounce within a few
/// oscillations without making the contact sticky).
pub const CONTACT_DAMPING_RATIO: f64 = 0.5;

/// A particle's contact with a wall.
#[derive(Clone, Copy, Debug)]
pub struct Touch {
    /// Force per unit thickness on the particle, N/mm.
    pub force: Vec2,
    /// Normal force on the wall (positive pressing), N/mm.
    pub normal_force: f64,
    /// Penetration `delta = d + dx/2` of the material surface, mm (> 0).
    pub penetration: f64,
    /// Normal approach speed `(v - u_wall) . n`, mm/s (positive moving into the wall).
    pub approach: f64,
}

impl ContactLaw {
    /// The contact of a particle of velocity `v` at `prox` (force clipped to be repulsive),
    /// or `None` out of contact.
    #[inline]
    pub fn touch(&self, prox: &Proximity, v: Vec2) -> Option<Touch> {
        let delta = prox.distance + self.offset;
        if delta <= 0.0 {
            return None;
        }
        let n = prox.normal;
        let approach = (v[0] - prox.velocity[0]) * n[0] + (v[1] - prox.velocity[1]) * n[1];
        let fn_ = (self.stiffness * delta + self.damping * approach).max(0.0);
        Some(Touch { force: [-fn_ * n[0], -fn_ * n[1]], normal_force: fn_, penetration: delta, approach })
    }

    /// Force per unit thickness on a particle of velocity `v` and the normal force it
    /// exerts on the wall (positive pressing), or `None` out of contact.
    #[inline]
    pub fn force(&self, prox: &Proximity, v: Vec2) -> Option<(Vec2, f64)> {
        self.touch(prox, v).map(|t| (t.force, t.normal_force))
    }

    /// Energy stored in the spring at penetration `delta`, N mm/mm.
    #[inline]
    pub fn spring_energy(&self, delta: f64) -> f64 {
        0.5 * self.stiffness * delta * delta
    }
}
