//! Material lines: the points that formed horizontal lines across the billet before the
//! corner, at their current positions (the shear lines of paper Fig. 7, SPEC §5.6).

use ecap_scene::{Frame, Vec2};

/// Rows of material points that were horizontal lines `step` mm apart in the reference
/// state: `(height above the lower face, current positions ordered by reference x)`.
pub fn material_rows(frame: &Frame, lower_y: f64, step: f64, res: f64, max_h: f64) -> Vec<(f64, Vec<Vec2>)> {
    let p = &frame.points;
    let hs: Vec<f64> = p.reference.iter().map(|r| r[1] - lower_y).collect();
    let mut out = Vec::new();
    let mut target = step;
    while target < max_h {
        let best = hs.iter().copied().min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()));
        if let Some(hb) = best.filter(|hb| (hb - target).abs() <= 0.5 * res) {
            let mut idx: Vec<usize> = (0..hs.len()).filter(|&i| (hs[i] - hb).abs() < 0.25 * res).collect();
            idx.sort_by(|&a, &b| p.reference[a][0].total_cmp(&p.reference[b][0]));
            out.push((hb, idx.iter().map(|&i| p.position[i]).collect()));
        }
        target += step;
    }
    out
}
