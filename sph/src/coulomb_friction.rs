//! Coulomb friction at the penalty wall contact (issue 15): the backward-Euler Coulomb law of
//! one particle over one step, solved in closed form as a return mapping of the trial
//! tangential force onto the Coulomb bound.
//!
//! With `t` the wall's unit tangent, `w = (v - u_wall) . t` the particle's slip speed, `b` the
//! tangential part of its acceleration from everything else (the pair terms and the walls
//! before this one), `m` its mass, `dt` the step and `F_n >= 0` this wall's normal force:
//!
//! - trial (stick) force, the one that stops the slip at the step's end:
//!   `f* = -m (w + dt b) / dt`;
//! - `f_t = f*` if `|f*| <= mu F_n` (stick), else `f_t = mu F_n sign(f*)` (slip),
//!
//! so `|f_t| <= mu F_n` always and `f_t` opposes the end-of-step slip `w + dt (b + f_t/m)`
//! (it is zero in stick, and has the trial's sign in slip). In 2D the tangent is a line, so
//! the return mapping is a clip. Each integrator's velocity update applies `dt f_t/m` over a
//! step (Störmer–Verlet: two half kicks of the same
//! force; Heun: its two stages), so a particle held by friction stops slipping within a step
//! (Heun: halves its slip each step) and stays stuck while `m |b| <= mu F_n`, the exact
//! Coulomb condition: there is no creep at stick. This is the one-particle form of the
//! friction of explicit kinematic contact (e.g. Bardenhagen, Brackbill & Sulsky 2000, the
//! material-point method's: the tangential correction needed to stick, capped at mu times
//! the normal one).
//!
//! Why not the regularised `f_t = -mu F_n w / sqrt(w² + v_eps²)`: at small slip it is a
//! dashpot `mu F_n / v_eps`, stable in an explicit step only while `mu F_n dt / (m v_eps)`
//! stays below 2, and at the die's pressures (`F_n ~ p dx`, `m = rho dx²`, `dt = C h / c`,
//! so the ratio is `mu p C (h/dx) / (rho c v_eps)`, about `10 mu p / v_eps` with `p` in MPa
//! and `v_eps` in mm/s for copper at C = 0.3, h = 1.3 dx) that asks `v_eps > 500 mm/s` at
//! mu = 0.1 and 1 GPa: 5 % of the piston speed, where a particle held at half the Coulomb
//! bound creeps at 0.58 `v_eps`, and the dead-metal zone (slower than 5 % of the piston
//! speed) could not be seen. The regularisation scale here is the time step instead: slip
//! below `mu F_n dt / m` (the speed the full bound removes in one step, the same ~10 mu p
//! mm/s) is stopped within a step, faster slip is Coulomb's kinetic friction exactly.
//! Approximations: `b` is frozen over the step, the neighbours' reaction to `f_t` enters at
//! the next evaluation, and the wall's own acceleration over the step is left out (a body
//! stuck to a wall accelerating at `a_w` along it lags by the slip `dt a_w`).
//!
//! The energy audit books the body's work on the friction at the step's mean slip,
//! `-f_t (w + w_end)/2` with the law's own end-of-step slip `w_end = w + dt (b + f_t/m)`:
//! booked at `w`, a particle stopped within a step would be charged `m w²`, twice the
//! kinetic energy it loses (measured: the coarse psi = 0 run at mu = 0.1 then missed the
//! balance by 5.6 % of the piston work).
//!
//! The law is stateless (no slip history): checkpoints, restarts and the thread-count
//! independence are those of the frictionless contact, and mu = 0 skips it entirely.

use ecap_scene::Vec2;

/// The friction a wall applies to one particle at one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Friction {
    /// Tangential force on the particle, N/mm.
    pub force: Vec2,
    /// Rate of work of the particle on the friction at the step's mean slip,
    /// `-f_t (w + dt (b + f_t/m)/2)`, N mm/mm/s (the kinetic energy a stop takes, `m w²/2`,
    /// over `dt`; in steady slip `mu F_n |w|`).
    pub power: f64,
    /// Whether the particle sticks (the trial force is within the bound).
    pub stick: bool,
}

/// The Coulomb friction (module comment) of a particle of mass `m` moving at `slip_velocity`
/// (its velocity minus the wall's) with acceleration `acc` from everything else, on a wall of
/// unit normal `n` pressing with the normal force `normal_force` (>= 0), friction
/// coefficient `mu`, over a step `dt`.
#[inline]
pub(crate) fn coulomb(
    mu: f64,
    normal_force: f64,
    n: Vec2,
    slip_velocity: Vec2,
    acc: Vec2,
    m: f64,
    dt: f64,
) -> Friction {
    let t = [-n[1], n[0]];
    let w = slip_velocity[0] * t[0] + slip_velocity[1] * t[1];
    let b = acc[0] * t[0] + acc[1] * t[1];
    let trial = -m * (w + dt * b) / dt;
    let bound = mu * normal_force;
    let (f, stick) = if trial.abs() <= bound { (trial, true) } else { (bound.copysign(trial), false) };
    // Work at the mean slip of the step the force acts over (the law's own end-of-step slip
    // `w + dt (b + f/m)`): at the slip before it, a stop within a step would book twice the
    // kinetic energy it takes.
    let mean_slip = w + 0.5 * dt * (b + f / m);
    Friction { force: [f * t[0], f * t[1]], power: -f * mean_slip, stick }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound, the stick force and the slip direction against hand values, on a wall
    /// whose tangent is not an axis.
    #[test]
    fn return_mapping_clips_the_trial_to_the_coulomb_bound() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let n = [s, s];
        let t = [-s, s];
        let (m, dt, fn_) = (2.0, 0.5, 10.0);
        // Slip 1 along t, nothing else: trial -m w/dt = -4, within mu F_n = 5: stick.
        let f = coulomb(0.5, fn_, n, [t[0], t[1]], [0.0, 0.0], m, dt);
        assert!(f.stick);
        assert!((f.force[0] + 4.0 * t[0]).abs() < 1e-12 && (f.force[1] + 4.0 * t[1]).abs() < 1e-12);
        // Stopped within the step: the work is at the mean slip 1/2, m w²/2 over dt.
        assert!((f.power - 2.0).abs() < 1e-12);
        // Normal components of the slip and the acceleration play no part.
        let g = coulomb(0.5, fn_, n, [t[0] + 3.0 * n[0], t[1] + 3.0 * n[1]], [7.0 * n[0], 7.0 * n[1]], m, dt);
        assert!((g.force[0] - f.force[0]).abs() < 1e-12 && (g.force[1] - f.force[1]).abs() < 1e-12);
        // Slip 2 plus a push 4 along t: trial -2 (2 + 2)/0.5 = -16, clipped to -5: slip.
        let f = coulomb(0.5, fn_, n, [2.0 * t[0], 2.0 * t[1]], [4.0 * t[0], 4.0 * t[1]], m, dt);
        assert!(!f.stick);
        assert!((f.force[0] + 5.0 * t[0]).abs() < 1e-12 && (f.force[1] + 5.0 * t[1]).abs() < 1e-12);
        // Net 4 - 5/2 along t: the slip grows from 2 to 2.75 over the step, mean 2.375.
        assert!((f.power - 5.0 * 2.375).abs() < 1e-12);
        // A push against a slower slip: the end-of-step slip is reversed, the friction too.
        let f = coulomb(0.5, fn_, n, [0.1 * t[0], 0.1 * t[1]], [-40.0 * t[0], -40.0 * t[1]], m, dt);
        assert!(!f.stick && (f.force[0] * t[0] + f.force[1] * t[1] - 5.0).abs() < 1e-12);
        // No normal force, no friction.
        let f = coulomb(0.5, 0.0, n, [t[0], t[1]], [0.0, 0.0], m, dt);
        assert_eq!(f.force, [0.0, 0.0]);
    }
}
