//! Hypoelastic deviatoric stress rate with the Jaumann (co-rotational) derivative, plane
//! strain (SPEC §2; Gray, Monaghan & Swift 2001 eq. 2.6):
//! `dS/dt = 2G (D - tr(D)/3 I) + W S - S W`, `D = sym(L)`, `W = skew(L)`, `L = grad v`.
//! `D_zz = 0` but `S_zz` is carried: `dS_zz/dt = -2G tr(D)/3`.

use crate::lanes::Real;

/// Deviatoric stress rate `[xx, yy, zz, xy]` (MPa/s) from the velocity gradient
/// `l = [dvx/dx, dvx/dy, dvy/dx, dvy/dy]` (1/s) and the deviator `s = [xx, yy, zz, xy]`, of
/// one particle or four ([`Real`]).
#[inline(always)]
pub(crate) fn stress_rate<T: Real>(l: [T; 4], s: [T; 4], shear_modulus: f64) -> [T; 4] {
    let g2 = 2.0 * shear_modulus;
    let tr3 = (l[0] + l[3]) / T::splat(3.0);
    let d_xy = (l[1] + l[2]) * 0.5;
    // Spin W_xy = (dvx/dy - dvy/dx)/2; (WS - SW)_xx = 2 W_xy S_xy, _xy = W_xy (S_yy - S_xx).
    let w = (l[1] - l[2]) * 0.5;
    [
        (l[0] - tr3) * g2 + w * 2.0 * s[3],
        (l[3] - tr3) * g2 - w * 2.0 * s[3],
        tr3 * -g2,
        d_xy * g2 + w * (s[1] - s[0]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rigid rotation only rotates the stress: its invariants do not change.
    #[test]
    fn rigid_rotation_is_objective() {
        let omega = 2.0;
        // v = omega (-y, x): dvx/dy = -omega, dvy/dx = omega.
        let l = [0.0, -omega, omega, 0.0];
        let mut s = [100.0, -40.0, -60.0, 30.0];
        let vm0 = ecap_scene::wilkins_return::von_mises(&s);
        let dt = 1e-4;
        for _ in 0..(std::f64::consts::FRAC_PI_2 / omega / dt) as usize {
            // Heun step.
            let k1 = stress_rate(l, s, 1e3);
            let p: [f64; 4] = std::array::from_fn(|i| s[i] + dt * k1[i]);
            let k2 = stress_rate(l, p, 1e3);
            s = std::array::from_fn(|i| s[i] + 0.5 * dt * (k1[i] + k2[i]));
        }
        let vm = ecap_scene::wilkins_return::von_mises(&s);
        assert!((vm - vm0).abs() < 1e-4 * vm0, "{vm} vs {vm0}");
        // A quarter turn swaps the normal stresses and flips the shear.
        assert!(
            (s[0] + 40.0).abs() < 0.1 && (s[1] - 100.0).abs() < 0.1 && (s[3] + 30.0).abs() < 0.1,
            "{s:?}"
        );
    }
}
