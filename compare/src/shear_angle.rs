//! Shear angle of initially horizontal material lines in the exit channel (SPEC §5.6).

use crate::abcd::in_exit_channel;
use crate::geometry::{cluster_1d, dot, fit_line};
use ecap_scene::case::Band;
use ecap_scene::{Die, Frame};
use serde::{Deserialize, Serialize};

/// The fitted angle of one material line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RowAngle {
    /// Reference height of the row above the lower face, mm.
    pub height_mm: f64,
    /// Points in the row.
    pub points: usize,
    /// Angle between the fitted line and the exit axis, degrees in [0, 90].
    pub angle_deg: f64,
}

/// Mean shear angle over the rows measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShearAngle {
    /// Mean of the row angles, degrees.
    pub angle_deg: f64,
    /// Sample standard deviation of the row angles, degrees (0 for one row).
    pub std_deg: f64,
    /// Every row measured.
    pub rows: Vec<RowAngle>,
}

/// Shear angle (SPEC §5.6). *Rows* are the points sharing one reference height (reference
/// `y` clustered with gap `row_gap_mm`); a row counts when its height above the lower face
/// `lower_face_y` lies in `band`, it has at least three points, and all of them are in the
/// exit channel ([`in_exit_channel`]: ahead of the inner corner, past the whole deformation
/// zone even when a corner gap widens it). Each row's current
/// positions get a total-least-squares line; its angle to the exit axis `e` is
/// `acos |d · e|` (0–90°). The result is the mean over the rows; `None` without a row.
pub fn shear_angle(
    frame: &Frame,
    die: &Die,
    lower_face_y: f64,
    band: Band,
    row_gap_mm: f64,
) -> Option<ShearAngle> {
    let pts = &frame.points;
    let e = die.exit_axis();
    let heights: Vec<f64> = pts.reference.iter().map(|r| r[1] - lower_face_y).collect();
    let mut rows = Vec::new();
    for row in cluster_1d(&heights, row_gap_mm) {
        let h = row.iter().map(|&i| heights[i]).sum::<f64>() / row.len() as f64;
        if row.len() < 3 || h < band.from_mm || h > band.to_mm {
            continue;
        }
        let cur: Vec<_> = row.iter().filter_map(|&i| pts.position.get(i).copied()).collect();
        if cur.len() != row.len() || cur.iter().any(|p| !in_exit_channel(die, *p)) {
            continue;
        }
        let Some((_, d)) = fit_line(&cur) else { continue };
        let angle = dot(d, e).abs().min(1.0).acos().to_degrees();
        rows.push(RowAngle { height_mm: h, points: cur.len(), angle_deg: angle });
    }
    if rows.is_empty() {
        return None;
    }
    let n = rows.len() as f64;
    let mean = rows.iter().map(|r| r.angle_deg).sum::<f64>() / n;
    let var = if rows.len() > 1 {
        rows.iter().map(|r| (r.angle_deg - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some(ShearAngle { angle_deg: mean, std_deg: var.sqrt(), rows })
}
