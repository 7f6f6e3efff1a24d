//! Penalty-regularised Coulomb friction of a node against a rigid obstacle (issue #15):
//! the return mapping onto the slip cone and its consistent, unsymmetric tangent.
//!
//! In the plane the tangent of an obstacle is a line, so the tangential traction is a
//! scalar `t` along `tau = (-n_y, n_x)`, the normal `n` (into the obstacle, [`crate::contact`])
//! turned by +90°. With the converged position `x_n` and tangential force `t_n` of the node
//! at the start of the increment (its history: the elastic slip is `t_n / k_t`), the
//! backward-Euler return mapping of Wriggers, *Computational Contact Mechanics* (2nd ed.,
//! 2006), §5.2.2 and Laursen, *Computational Contact and Impact Mechanics* (2002), §5.3 is
//!
//! - trial (stick): `t_tr = t_n + k_t tau . (x - x_n)`;
//! - slip function `phi = |t_tr| - mu f_N`, normal force `f_N = k (g + delta)` (the penalty's);
//! - stick, `phi <= 0`: `t = t_tr`; slip, `phi > 0`: `t = mu f_N sign(t_tr)`;
//! - dissipation in the increment `D = t (t_tr - t) / k_t >= 0` (zero in stick), the slip
//!   `(t_tr - t) / k_t` times the traction.
//!
//! The node's residual gets `t tau` (the obstacle pushes `-t tau` on it, against the slip)
//! and the tangent `K = tau (x) dt/dx + t dtau/dx` with `dtau/dx = R dn/dx` (`R` the +90°
//! turn) and
//! - stick: `dt/dx = k_t (tau + (dtau/dx)^T (x - x_n))` (symmetric up to the curvature term);
//! - slip: `dt/dx = mu k sign(t_tr) n`, so `K = mu k sign(t_tr) tau (x) n + t dtau/dx`:
//!   unsymmetric, which the GMRES solve on the symmetric part's `LDLᵀ` takes as it takes F-bar.
//!
//! `dn/dx` is the obstacle's normal gradient, taken where the penalty takes it (beyond
//! `delta` into the obstacle; zero before, as in the normal law) so the pair is one law.

use crate::contact::Obstacle;
use ecap_scene::Vec2;

/// The friction law of one obstacle: Coulomb coefficient and tangential penalty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coulomb {
    /// Coulomb coefficient mu (> 0; a frictionless obstacle has no law at all).
    pub mu: f64,
    /// Tangential penalty `k_t`, N/mm per mm of elastic slip (per unit thickness).
    pub stiffness: f64,
}

impl Coulomb {
    /// Refuses a law whose mu or stiffness is not positive and finite (`what` names it).
    pub fn check(&self, what: &str) -> Result<(), crate::FemError> {
        let ok = |v: f64| v > 0.0 && v.is_finite();
        if ok(self.mu) && ok(self.stiffness) {
            Ok(())
        } else {
            Err(crate::FemError::Settings(format!(
                "{what} mu = {} and stiffness = {} must be positive",
                self.mu, self.stiffness
            )))
        }
    }
}

/// One node's friction at an iterate: the tangential force, its residual contribution and
/// tangent, whether it sticks, and the dissipation of the increment so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionOut {
    /// Tangential force `t` along `tau` (the new history value when the increment converges).
    pub traction: f64,
    /// Force to add to the node's residual, `t tau`.
    pub force: [f64; 2],
    /// Its derivative with respect to the node's position, `d force_i / d x_j`.
    pub tangent: [[f64; 2]; 2],
    /// True inside the slip cone (no slip beyond the penalty's elastic slip).
    pub stick: bool,
    /// Frictional dissipation of the increment, `t (t_tr - t) / k_t`, N mm / mm.
    pub dissipation: f64,
}

/// The return mapping (module header) of a node at `x` in contact with `obstacle` (normal
/// penalty `k`, onset `gap_tol`), from its converged position `x_n` and tangential force
/// `t_n`. `None` when the node is clear of the obstacle (its history then ends).
pub fn friction(
    obstacle: &dyn Obstacle,
    law: Coulomb,
    x: Vec2,
    x_n: Vec2,
    t_n: f64,
    k: f64,
    gap_tol: f64,
) -> Option<FrictionOut> {
    let q = obstacle.query(x);
    if q.distance.is_nan() || q.distance <= -gap_tol {
        return None;
    }
    let (d, n) = (q.distance, q.normal);
    let tau = [-n[1], n[0]];
    let dx = [x[0] - x_n[0], x[1] - x_n[1]];
    let kt = law.stiffness;
    let t_tr = t_n + kt * (tau[0] * dx[0] + tau[1] * dx[1]);
    let f_n = k * (d + gap_tol);
    let limit = law.mu * f_n;
    // dtau/dx = R dn/dx: dtau_0 = -dn_1, dtau_1 = dn_0.
    let dtau = if d > gap_tol {
        let dn = obstacle.normal_gradient(x, 1e-4 * d.max(gap_tol));
        [[-dn[1][0], -dn[1][1]], [dn[0][0], dn[0][1]]]
    } else {
        [[0.0; 2]; 2]
    };
    let cone = return_to_cone(t_tr, limit, kt);
    let (t, stick) = (cone.traction, cone.stick);
    let dt = if stick {
        // dt/dx_j = k_t (tau_j + sum_i dtau_i/dx_j dx_i).
        [
            kt * (tau[0] + dtau[0][0] * dx[0] + dtau[1][0] * dx[1]),
            kt * (tau[1] + dtau[0][1] * dx[0] + dtau[1][1] * dx[1]),
        ]
    } else {
        let s = t_tr.signum();
        [law.mu * k * s * n[0], law.mu * k * s * n[1]]
    };
    let mut tangent = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            tangent[i][j] = tau[i] * dt[j] + t * dtau[i][j];
        }
    }
    Some(FrictionOut {
        traction: t,
        force: [t * tau[0], t * tau[1]],
        tangent,
        stick,
        dissipation: cone.dissipation,
    })
}

/// The scalar return mapping both faces share: the trial force `t_tr` stays if it is inside
/// the cone `|t_tr| <= limit`, else it returns to `limit sign(t_tr)`; the dissipation is
/// `t (t_tr - t) / k_t` (module header).
struct Cone {
    traction: f64,
    stick: bool,
    dissipation: f64,
}

fn return_to_cone(t_tr: f64, limit: f64, kt: f64) -> Cone {
    let stick = t_tr.abs() <= limit;
    let t = if stick { t_tr } else { limit * t_tr.signum() };
    Cone { traction: t, stick, dissipation: t * (t_tr - t) / kt }
}

/// One piston-face node's friction at an iterate ([`piston_friction`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PistonOut {
    /// Tangential force `t` along +x on the node's residual (the new history value).
    pub traction: f64,
    /// `dt/dx` in stick (`k_t`, the node's own x); 0 in slip.
    pub stick_stiffness: f64,
    /// `dt/df_N` in slip (`mu sign(t_tr)`: the cone follows the normal force); 0 in stick.
    pub normal_factor: f64,
    /// True inside the slip cone.
    pub stick: bool,
    /// Frictional dissipation of the increment, `t (t_tr - t) / k_t`, N mm / mm.
    pub dissipation: f64,
}

/// The same return mapping for a node of the piston face: its normal (y) displacement is
/// prescribed, so the normal force `f_N` is the node's reaction, not a penalty, and the
/// flat piston does not move sideways, so the tangent is +x. From the converged x position
/// `x_n` and force `t_n`: `t_tr = t_n + k_t (x - x_n)`; stick `|t_tr| <= mu f_N`, else
/// `t = mu f_N sign(t_tr)`. In slip `t` depends on the reaction, i.e. on every dof of the
/// node's elements, which makes the tangent's row `-mu sign(t_tr)` times the reaction's.
/// A node the piston does not press (`f_N <= 0`) carries no friction.
pub fn piston_friction(law: Coulomb, x: f64, x_n: f64, t_n: f64, f_n: f64) -> PistonOut {
    let kt = law.stiffness;
    let t_tr = t_n + kt * (x - x_n);
    let cone = return_to_cone(t_tr, law.mu * f_n.max(0.0), kt);
    let pressed_slip = !cone.stick && f_n > 0.0;
    PistonOut {
        traction: cone.traction,
        stick_stiffness: if cone.stick { kt } else { 0.0 },
        normal_factor: if pressed_slip { law.mu * t_tr.signum() } else { 0.0 },
        stick: cone.stick,
        dissipation: cone.dissipation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::FlatWall;
    use ecap_scene::WallQuery;

    /// A rigid disk (the material outside it), for a curved wall's normal gradient.
    struct Disk {
        centre: Vec2,
        radius: f64,
    }

    impl Obstacle for Disk {
        fn query(&self, p: Vec2) -> WallQuery {
            let r = [self.centre[0] - p[0], self.centre[1] - p[1]];
            let l = r[0].hypot(r[1]);
            let n = [r[0] / l, r[1] / l];
            let d = self.radius - l;
            WallQuery { distance: d, closest: [p[0] + d * n[0], p[1] + d * n[1]], normal: n }
        }
    }

    /// The tangent is the derivative of the force (central differences) in stick and in
    /// slip, on a flat wall and on a curved one, and the slip force sits on the cone.
    #[test]
    fn friction_tangent_matches_finite_differences_in_stick_and_slip() {
        let (k, gap_tol) = (1e6, 1e-6);
        let law = Coulomb { mu: 0.3, stiffness: 1e6 };
        let flat = FlatWall::new([0.0, 0.0], [0.3, -1.0]);
        let disk = Disk { centre: [0.0, -10.0], radius: 10.0 };
        let cases: [(&dyn Obstacle, Vec2, Vec2, f64, bool); 6] = [
            // (obstacle, x, x_n, t_n, expect stick)
            (&flat, [0.1, 0.029], [0.1, 0.029], 0.0, true),
            (&flat, [0.1002, 0.029], [0.1, 0.029], 20.0, true),
            (&flat, [0.13, 0.035], [0.1, 0.031], -50.0, false),
            (&flat, [0.07, 0.02], [0.1, 0.031], 50.0, false),
            (&disk, [0.5, -0.03], [0.5001, -0.0301], 10.0, true),
            (&disk, [0.5, -0.03], [0.45, -0.032], 0.0, false),
        ];
        for (c, (ob, x, x_n, t_n, stick)) in cases.into_iter().enumerate() {
            let out = friction(ob, law, x, x_n, t_n, k, gap_tol).expect("in contact");
            assert_eq!(out.stick, stick, "case {c}: {out:?}");
            let f_n = k * (ob.query(x).distance + gap_tol);
            if stick {
                assert!(out.traction.abs() <= law.mu * f_n && out.dissipation == 0.0, "case {c}: {out:?}");
            } else {
                assert!((out.traction.abs() - law.mu * f_n).abs() < 1e-9 * f_n, "case {c}: {out:?}");
                assert!(out.dissipation > 0.0, "case {c}: {out:?}");
            }
            let h = 1e-8;
            let scale = k.max(out.tangent.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())));
            for j in 0..2 {
                let (mut xp, mut xm) = (x, x);
                xp[j] += h;
                xm[j] -= h;
                let fp = friction(ob, law, xp, x_n, t_n, k, gap_tol).unwrap();
                let fm = friction(ob, law, xm, x_n, t_n, k, gap_tol).unwrap();
                assert_eq!((fp.stick, fm.stick), (stick, stick), "case {c}: the step crossed the cone");
                for i in 0..2 {
                    let fd = (fp.force[i] - fm.force[i]) / (2.0 * h);
                    let an = out.tangent[i][j];
                    assert!((fd - an).abs() < 1e-5 * scale, "case {c}: K[{i}][{j}] {an:.6e} vs FD {fd:.6e}");
                }
            }
            // Slip: the unsymmetric part mu k tau (x) n is there.
            if !stick {
                let asym = (out.tangent[0][1] - out.tangent[1][0]).abs();
                assert!(asym > 1e-3 * law.mu * k, "case {c}: slip tangent symmetric {:?}", out.tangent);
            }
        }
        // Clear of the obstacle: no friction (the history ends).
        assert!(friction(&flat, law, [0.0, 0.1], [0.0, 0.1], 5.0, k, gap_tol).is_none());
    }
}
