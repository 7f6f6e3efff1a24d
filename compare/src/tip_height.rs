//! Tip height and front profile of the billet's closed outline on the material's surface
//! (SPEC §5.1; the outline from [`crate::surface`]).

use crate::geometry::dot;
use ecap_scene::{Die, RunResult, Vec2};
use serde::{Deserialize, Serialize};

/// The tip of an outline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tip {
    /// Tip height: cross-channel extent of the tip, mm.
    pub height_mm: f64,
    /// Exit-axis coordinate of the face's foremost point, mm from the inner corner.
    pub foremost_mm: f64,
    /// Cross-channel coordinates (from the inner wall) of the tip's two ends, mm.
    pub cross_range_mm: [f64; 2],
}

/// Tip height of an open polyline `face` (current positions, in order along it).
///
/// With `s = p · e` the coordinate along the exit axis `e` and `c = p · n` across it (`n`
/// from the inner towards the outer wall), the *foremost point* is the vertex of largest
/// `s`. The *tip* is the connected part of the polyline containing it on which
/// `s >= s_max - depth` (clipped by linear interpolation on the two segments that
/// cross that level). **Tip height** = `max c - min c` over the tip. `None` when the face
/// has fewer than two points or has not reached the exit channel (`s_max <= 0`).
pub fn tip_height(face: &[Vec2], die: &Die, depth_mm: f64) -> Option<Tip> {
    if face.len() < 2 {
        return None;
    }
    let e = die.exit_axis();
    let n = die.exit_cross();
    let s: Vec<f64> = face.iter().map(|p| dot(*p, e)).collect();
    let c: Vec<f64> = face.iter().map(|p| dot(*p, n)).collect();
    let (k, s_max) = s.iter().copied().enumerate().max_by(|a, b| a.1.total_cmp(&b.1))?;
    if s_max.is_nan() || s_max <= 0.0 {
        return None;
    }
    let level = s_max - depth_mm.max(0.0);
    let (mut lo, mut hi) = (c[k], c[k]);
    let mut take = |v: f64| {
        lo = lo.min(v);
        hi = hi.max(v);
    };
    for dir in [-1isize, 1] {
        let mut i = k as isize;
        loop {
            let j = i + dir;
            if j < 0 || j as usize >= face.len() {
                break;
            }
            let (iu, ju) = (i as usize, j as usize);
            if s[ju] >= level {
                take(c[ju]);
                i = j;
            } else {
                let t = (s[iu] - level) / (s[iu] - s[ju]);
                take(c[iu] + t * (c[ju] - c[iu]));
                break;
            }
        }
    }
    Some(Tip { height_mm: hi - lo, foremost_mm: s_max, cross_range_mm: [lo, hi] })
}

/// One point of the tip height against stroke.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TipSample {
    /// Piston travel, mm.
    pub stroke_mm: f64,
    /// Tip height at that stroke (null before the front reaches the exit channel), mm.
    pub tip_height_mm: Option<f64>,
    /// Foremost point along the exit axis, mm.
    pub foremost_mm: Option<f64>,
}

/// [`outline_tip_height`] of the material's surface ([`crate::surface::material_outline`])
/// in every frame of a run, in frame order.
pub fn tip_height_vs_stroke(result: &RunResult, die: &Die, depth_mm: f64) -> Vec<TipSample> {
    result
        .frames
        .iter()
        .map(|f| {
            let outline = crate::surface::material_outline(result, f);
            let tip = outline_tip_height(&outline, die, depth_mm);
            TipSample {
                stroke_mm: f.stroke_mm,
                tip_height_mm: tip.as_ref().map(|t| t.height_mm),
                foremost_mm: tip.as_ref().map(|t| t.foremost_mm),
            }
        })
        .collect()
}

/// Tip height of a closed outline (SPEC §5.1): the tip is the connected part of the loop
/// that contains its foremost point and lies within `depth_mm` of it along the exit axis
/// (`s >= s_max - depth`); height = `max c - min c` over it. The loop is opened opposite
/// its foremost point and measured by [`tip_height`], so the tip may span the loop's start.
pub fn outline_tip_height(outline: &[Vec2], die: &Die, depth_mm: f64) -> Option<Tip> {
    let e = die.exit_axis();
    let (k, _) = outline.iter().enumerate().max_by(|a, b| dot(*a.1, e).total_cmp(&dot(*b.1, e)))?;
    let n = outline.len();
    let start = (k + n - n / 2) % n;
    let mut opened: Vec<Vec2> = (0..n).map(|i| outline[(start + i) % n]).collect();
    // Close the loop so the segment between its last and first point counts too.
    opened.push(outline[start]);
    tip_height(&opened, die, depth_mm)
}

/// Depths of the front profile as fractions of the channel width W (SPEC §5.1).
pub const PROFILE_DEPTHS_W: [f64; 5] = [0.025, 0.05, 0.1, 0.2, 0.4];

/// One point of the front profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfilePoint {
    /// Depth behind the foremost point, in channel widths.
    pub depth_w: f64,
    /// Depth, mm.
    pub depth_mm: f64,
    /// Tip height at that depth (null before the front is in the exit channel), mm.
    pub tip_height_mm: Option<f64>,
}

/// The front profile: [`outline_tip_height`] at every depth of [`PROFILE_DEPTHS_W`].
pub fn front_profile(outline: &[Vec2], die: &Die) -> Vec<ProfilePoint> {
    PROFILE_DEPTHS_W
        .iter()
        .map(|&dw| {
            let d = dw * die.width;
            ProfilePoint {
                depth_w: dw,
                depth_mm: d,
                tip_height_mm: outline_tip_height(outline, die, d).map(|t| t.height_mm),
            }
        })
        .collect()
}

/// Height of the outline's foremost point above the exit channel's outer wall (the exit
/// floor), in channel widths.
pub fn apex_height_w(outline: &[Vec2], die: &Die) -> Option<f64> {
    let (e, n) = (die.exit_axis(), die.exit_cross());
    let apex = outline.iter().max_by(|a, b| dot(**a, e).total_cmp(&dot(**b, e)))?;
    Some((die.width - dot(*apex, n)) / die.width)
}

/// The depth (in W) at which a front profile reaches tip height `value`, by linear
/// interpolation between its points; `None` outside the profile.
pub fn depth_at_height(profile: &[ProfilePoint], value: f64) -> Option<f64> {
    profile.windows(2).find_map(|p| {
        let (a, b) = (p[0].tip_height_mm?, p[1].tip_height_mm?);
        ((a - value) * (b - value) <= 0.0 && a != b)
            .then(|| p[0].depth_w + (value - a) / (b - a) * (p[1].depth_w - p[0].depth_w))
    })
}
