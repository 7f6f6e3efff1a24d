//! Artificial stress against the tensile instability (Monaghan 2000; Gray, Monaghan &
//! Swift 2001 eqs. 4.6–4.9).
//!
//! In the principal frame of the particle's Cauchy stress, `R'_ii = -eps sigma'_ii / rho²`
//! where `sigma'_ii > 0` (tension) and 0 otherwise; rotated back to x–y. The pair term
//! `(R_a + R_b) f_ab^n`, `f_ab = W(r_ab)/W(dx)`, is added to the momentum equation.

/// Artificial stress `[R_xx, R_yy, R_xy]` (MPa per (t/mm³)²) of the in-plane Cauchy stress
/// `[s_xx, s_yy, s_xy]` at density `rho`, coefficient `eps`.
#[inline(always)]
pub fn artificial_stress(sigma: [f64; 3], rho: f64, eps: f64) -> [f64; 3] {
    let [sxx, syy, sxy] = sigma;
    let mean = 0.5 * (sxx + syy);
    let half = 0.5 * (sxx - syy);
    let radius = (half * half + sxy * sxy).sqrt();
    let (s1, s2) = (mean + radius, mean - radius);
    if s1 <= 0.0 {
        return [0.0; 3];
    }
    let k = -eps / (rho * rho);
    let r1 = k * s1;
    let r2 = if s2 > 0.0 { k * s2 } else { 0.0 };
    // Principal direction of s1: cos 2theta = half/radius, sin 2theta = sxy/radius.
    let (c2, s2t) = if radius > 0.0 { (half / radius, sxy / radius) } else { (1.0, 0.0) };
    let cc = 0.5 * (1.0 + c2);
    let ss = 0.5 * (1.0 - c2);
    let sc = 0.5 * s2t;
    [r1 * cc + r2 * ss, r1 * ss + r2 * cc, (r1 - r2) * sc]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acts_on_tension_only_in_the_principal_frame() {
        // Pure compression: nothing.
        assert_eq!(artificial_stress([-10.0, -20.0, 3.0], 1.0, 0.3), [0.0; 3]);
        // Uniaxial tension along x.
        let r = artificial_stress([10.0, 0.0, 0.0], 1.0, 0.3);
        assert!((r[0] + 3.0).abs() < 1e-12 && r[1].abs() < 1e-12 && r[2].abs() < 1e-12);
        // Pure shear tau: principal +tau at 45°, so R = -eps tau/2 [1, 1, 1].
        let r = artificial_stress([0.0, 0.0, 10.0], 1.0, 0.3);
        for v in r {
            assert!((v + 1.5).abs() < 1e-12, "{r:?}");
        }
    }
}
