//! Analytical one-pass strains of ECAP (SPEC §5.3, §5.6).
//!
//! Iwahashi et al. (1996): `eps = (2 cot(phi/2 + psi/2) + psi cosec(phi/2 + psi/2)) / sqrt 3`.
//! The form without the cosecant, `eps = (2 cot(phi/2 + psi/2) + psi) / sqrt 3`, is what
//! Fagan et al. (2012) label Alkorta & Gil Sevillano; it is also credited to Goforth et al.
//! (2000). Angles in radians.

/// Iwahashi et al. (1996) equivalent strain of one pass.
pub fn iwahashi_strain(phi: f64, psi: f64) -> f64 {
    let a = 0.5 * (phi + psi);
    (2.0 / a.tan() + psi / a.sin()) / 3f64.sqrt()
}

/// The "Alkorta & Gil Sevillano" strain as the paper labels it (Goforth et al. 2000 form).
pub fn alkorta_strain(phi: f64, psi: f64) -> f64 {
    let a = 0.5 * (phi + psi);
    (2.0 / a.tan() + psi) / 3f64.sqrt()
}

/// Simple shear of one pass implied by Iwahashi's strain: `gamma = sqrt 3 eps`.
pub fn iwahashi_shear(phi: f64, psi: f64) -> f64 {
    3f64.sqrt() * iwahashi_strain(phi, psi)
}

/// Angle (radians) to the flow direction of a line that was transverse to the flow before
/// a simple shear `gamma`: `atan(1 / gamma)` (Zhu & Lowe 2000; 26.6° for gamma = 2).
pub fn shear_angle(gamma: f64) -> f64 {
    (1.0 / gamma).atan()
}

/// Slip-line steady punch pressure of a frictionless sharp die for a perfectly plastic
/// billet, `p = 2k = 2 sigma_y0 / sqrt 3` (MPa; Segal 1981).
pub fn slip_line_pressure(yield_stress: f64) -> f64 {
    2.0 * yield_stress / 3f64.sqrt()
}

/// Kim et al. effective outer angle (SPEC §5.4): the Iwahashi outer angle whose arc ends
/// at mean distance `d` from the sharp outer corner, `R = sqrt(W² + (W - d)²)`,
/// `psi_eff = 2 asin(W / R) - phi` (phi = 90°). Radians.
pub fn effective_outer_angle(width: f64, d: f64, phi: f64) -> f64 {
    let r = (width * width + (width - d) * (width - d)).sqrt();
    2.0 * (width / r).asin() - phi
}

/// The pressing-pressure bound of SPEC §5.7 for a perfectly plastic, frictionless billet.
#[derive(Clone, Debug, PartialEq)]
pub struct PressureBound {
    /// The bound on the steady piston pressure, MPa.
    pub pressure: f64,
    /// Whose solution it is.
    pub name: &'static str,
    /// Exact (the slip-line solution of a sharp 90° die, H = 0) or only an upper bound.
    pub exact: bool,
}

/// `p <= k (2 cot((phi + psi)/2) + psi)`, `k = sigma_y0 / sqrt 3` (MPa): Segal's single
/// shear plane `2k cot(phi/2)` for a sharp outer corner, Alkorta & Gil Sevillano's upper
/// bound for an outer arc. Exact only for phi = 90°, psi = 0, a sharp inner corner and no
/// hardening, where the shear plane meets both walls at 45°.
pub fn pressure_bound(
    phi: f64,
    psi: f64,
    inner_radius: f64,
    yield_stress: f64,
    hardening: f64,
) -> PressureBound {
    let k = yield_stress / 3f64.sqrt();
    let pressure = k * (2.0 / (0.5 * (phi + psi)).tan() + psi);
    let sharp = psi.abs() < 1e-12;
    let exact =
        sharp && (phi - std::f64::consts::FRAC_PI_2).abs() < 1e-9 && inner_radius == 0.0 && hardening == 0.0;
    let name =
        if sharp { "Segal single shear plane 2k cot(phi/2)" } else { "Alkorta & Gil Sevillano upper bound" };
    PressureBound { pressure, name, exact }
}
