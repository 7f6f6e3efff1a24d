//! Average equivalent plastic strain over the ABCD band (SPEC §5.3).

use crate::geometry::cross;
use ecap_scene::case::Band;
use ecap_scene::{Die, Frame, Vec2};
use serde::{Deserialize, Serialize};

/// Whether `p` is past the corner: on the exit side of the line through the inner and the
/// sharp outer corner (the Segal shear plane).
pub fn past_corner(die: &Die, p: Vec2) -> bool {
    let c = die.geometry().sharp_outer_corner_mm;
    // Same orientation test as `Die::contains`: the entry channel is where cross(c, p) <= 0.
    cross(c, p) > 0.0
}

/// Whether `p` is in the exit channel: ahead of the inner corner along the exit axis
/// (`p · e > 0`, for phi = 90° `x > 0`), where the material has left the corner.
pub fn in_exit_channel(die: &Die, p: Vec2) -> bool {
    crate::geometry::dot(p, die.exit_axis()) > 0.0
}

/// Volume-weighted PEEQ of the band and how much of it has passed the corner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AbcdStrain {
    /// `Σ V_i eps_i / Σ V_i` over the band's points.
    pub mean: f64,
    /// Points in the band.
    pub points: usize,
    /// Volume fraction of the band that is past the corner (1 for the SPEC's intent).
    pub fraction_past_corner: f64,
}

/// The points of `frame` in the band of material initially `band.from_mm` to `band.to_mm`
/// above the lower face at `lower_face_y` (reference coordinates, the full width), with
/// their weights: the current point volumes, or 1 each if the volumes are missing.
pub fn band_weights(frame: &Frame, band: Band, lower_face_y: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
    let pts = &frame.points;
    let use_vol = pts.volume.len() == pts.len() && pts.volume.iter().any(|v| *v > 0.0);
    (0..pts.len().min(pts.eps_p.len())).filter_map(move |i| {
        let h = pts.reference.get(i)?[1] - lower_face_y;
        (band.from_mm..=band.to_mm)
            .contains(&h)
            .then(|| (i, if use_vol { pts.volume[i].max(0.0) } else { 1.0 }))
    })
}

/// Average equivalent plastic strain over the band (see [`band_weights`]):
/// `Σ V_i eps_p,i / Σ V_i`. `None` if the band holds no point.
pub fn abcd_strain(frame: &Frame, band: Band, lower_face_y: f64, die: &Die) -> Option<AbcdStrain> {
    let pts = &frame.points;
    let (mut sv, mut se, mut sp, mut n) = (0.0, 0.0, 0.0, 0usize);
    for (i, v) in band_weights(frame, band, lower_face_y) {
        sv += v;
        se += v * pts.eps_p[i];
        if past_corner(die, pts.position[i]) {
            sp += v;
        }
        n += 1;
    }
    (n > 0 && sv > 0.0).then(|| AbcdStrain { mean: se / sv, points: n, fraction_past_corner: sp / sv })
}
