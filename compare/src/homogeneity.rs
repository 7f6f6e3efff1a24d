//! Strain inhomogeneity across the billet's width in the steady zone (SPEC §5.8).

use crate::abcd::in_exit_channel;
use crate::geometry::cluster_1d;
use ecap_scene::case::Band;
use ecap_scene::{Die, Frame};
use serde::{Deserialize, Serialize};

/// The PEEQ profile across the width and its spread.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inhomogeneity {
    /// `(eps_max - eps_min) / eps_avg` of the profile.
    pub index: f64,
    /// Coefficient of variation of the profile: population std over mean of the columns.
    pub cv: f64,
    /// Volume-weighted mean PEEQ of all steady-zone points.
    pub mean: f64,
    /// `(reference x, mm; volume-weighted column PEEQ)` from the outer to the inner wall.
    pub profile: Vec<(f64, f64)>,
}

/// Inhomogeneity index (SPEC §5.8). The *steady zone* is the material initially `band`
/// above the lower face (`lower_face_y`) that is now in the exit channel ([`in_exit_channel`]).
/// Its points are grouped into *columns* across the width by reference `x` (clustered with
/// gap `column_gap_mm`; more than 64 clusters are binned into 20 equal bins); the profile
/// is each column's volume-weighted mean PEEQ. `index = (max - min) / eps_avg` with
/// `eps_avg` the volume-weighted mean over the zone, `cv = std / mean` of the profile.
/// `None` with fewer than two columns or a zero mean.
pub fn inhomogeneity(
    frame: &Frame,
    die: &Die,
    lower_face_y: f64,
    band: Band,
    column_gap_mm: f64,
) -> Option<Inhomogeneity> {
    let pts = &frame.points;
    let use_vol = pts.volume.len() == pts.len() && pts.volume.iter().any(|v| *v > 0.0);
    let sel: Vec<usize> = (0..pts.len().min(pts.reference.len()).min(pts.eps_p.len()))
        .filter(|&i| {
            let h = pts.reference[i][1] - lower_face_y;
            h >= band.from_mm && h <= band.to_mm && in_exit_channel(die, pts.position[i])
        })
        .collect();
    let xs: Vec<f64> = sel.iter().map(|&i| pts.reference[i][0]).collect();
    let mut cols = cluster_1d(&xs, column_gap_mm);
    if cols.len() > 64 {
        let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
        let nb = 20usize;
        let mut bins = vec![Vec::new(); nb];
        for (k, x) in xs.iter().enumerate() {
            let b = (((x - lo) / (hi - lo).max(1e-12)) * nb as f64).floor() as usize;
            bins[b.min(nb - 1)].push(k);
        }
        cols = bins.into_iter().filter(|b| !b.is_empty()).collect();
    }
    if cols.len() < 2 {
        return None;
    }
    let weight = |i: usize| if use_vol { pts.volume[i].max(0.0) } else { 1.0 };
    let mut profile = Vec::with_capacity(cols.len());
    let (mut sv, mut se) = (0.0, 0.0);
    for col in &cols {
        let (mut cv, mut ce, mut cx) = (0.0, 0.0, 0.0);
        for &k in col {
            let i = sel[k];
            let v = weight(i);
            cv += v;
            ce += v * pts.eps_p[i];
            cx += xs[k];
        }
        if cv > 0.0 {
            profile.push((cx / col.len() as f64, ce / cv));
        }
        sv += cv;
        se += ce;
    }
    if profile.len() < 2 || sv <= 0.0 {
        return None;
    }
    let avg = se / sv;
    let (mn, mx) =
        profile.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.1), h.max(p.1)));
    let m = profile.iter().map(|p| p.1).sum::<f64>() / profile.len() as f64;
    let var = profile.iter().map(|p| (p.1 - m).powi(2)).sum::<f64>() / profile.len() as f64;
    if avg == 0.0 || m == 0.0 {
        return None;
    }
    Some(Inhomogeneity { index: (mx - mn) / avg, cv: var.sqrt() / m, mean: avg, profile })
}
