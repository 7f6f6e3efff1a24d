//! The energy balance of the ABCD band (SPEC §5.7): the band's mean plastic work density
//! against the piston work per travel, `F ≈ W <w_p>_ABCD` for the material that passed the
//! corner, and the plastic share of the piston work from the energy history.

use crate::abcd::band_weights;
use ecap_scene::case::Band;
use ecap_scene::{Frame, RunResult};

/// Volume-weighted band means of the PEEQ and of the plastic work density
/// `w_p = sigma_y0 eps + H eps² / 2` (MPa) over the material initially `band` above the
/// lower face at `lower_y` (the ABCD band of SPEC §5.3).
pub fn band_work(frame: &Frame, band: Band, lower_y: f64, sigma_y0: f64, h: f64) -> Option<(f64, f64)> {
    let eps = &frame.points.eps_p;
    let (mut sv, mut se, mut sw) = (0.0, 0.0, 0.0);
    for (i, v) in band_weights(frame, band, lower_y) {
        let e = eps[i];
        sv += v;
        se += v * e;
        sw += v * (sigma_y0 * e + 0.5 * h * e * e);
    }
    (sv > 0.0).then(|| (se / sv, sw / sv))
}

/// Plastic and external work per piston travel over the second half of the stroke, N/mm
/// (from the energy history): `(ΔW_p / Δu, ΔW_ext / Δu)`.
pub fn history_rates(r: &RunResult) -> Option<(f64, f64)> {
    let half = 0.5 * r.stroke_mm;
    let a = r.history.iter().find(|s| s.stroke_mm >= half)?;
    let b = r.history.last()?;
    let du = b.stroke_mm - a.stroke_mm;
    (du > 0.45 * r.stroke_mm)
        .then(|| ((b.plastic_work - a.plastic_work) / du, (b.external_work - a.external_work) / du))
}

/// Elastic energy left in `frame` from its stresses (Hencky, small elastic strain):
/// `sum V (p² / 2K + s:s / 4G)` with bulk modulus `k` and shear modulus `g`, N mm / mm.
pub fn elastic_energy(frame: &Frame, k: f64, g: f64) -> f64 {
    frame
        .points
        .stress
        .iter()
        .zip(&frame.points.volume)
        .map(|(s, v)| {
            let p = (s[0] + s[1] + s[2]) / 3.0;
            let d = [s[0] - p, s[1] - p, s[2] - p];
            let ss = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 2.0 * s[3] * s[3];
            v * (p * p / (2.0 * k) + ss / (4.0 * g))
        })
        .sum()
}
