//! Front-shape distance between two closed outlines (SPEC §5.1).
//!
//! The *front* of an outline is its part within `region` of its own foremost point along the
//! exit axis (`s >= s_max - region`, segments clipped at that level). With `d_B(x)` the
//! distance from `x` to the whole outline B, the symmetric **mean** distance is
//! `(∫_{front A} d_B dl + ∫_{front B} d_A dl) / (L_A + L_B)` (arc-length weighted, so the
//! density of an outline's vertices does not matter) and the **maximum** is
//! `max(max_{front A} d_B, max_{front B} d_A)`. Distances are taken to the other's whole
//! outline, so a front that reaches further back than the other's does not meet an
//! artificial end.

use crate::geometry::{dot, norm, sub};
use ecap_scene::{Die, Vec2};
use serde::{Deserialize, Serialize};

/// Front region behind the foremost point, in channel widths (SPEC §5.1: 2 W).
pub const FRONT_REGION_W: f64 = 2.0;

/// Largest arc length of one integration piece, in channel widths (W/1000: the midpoint
/// rule's error on the piecewise smooth distance is far below a micrometre).
pub const SAMPLE_STEP_W: f64 = 1e-3;

/// The front-shape distance of two outlines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontDistance {
    /// Symmetric mean distance, mm.
    pub mean_mm: f64,
    /// Maximum distance, mm.
    pub max_mm: f64,
    /// Mean over the channel width W.
    pub mean_w: f64,
    /// Maximum over W.
    pub max_w: f64,
    /// Front region used, mm behind each outline's foremost point.
    pub region_mm: f64,
}

/// Distance from `p` to the closed polygon `poly`.
pub fn distance_to_loop(p: Vec2, poly: &[Vec2]) -> f64 {
    let n = poly.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let ab = sub(b, a);
        let l2 = dot(ab, ab);
        let t = if l2 > 0.0 { (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
        best = best.min(norm(sub(p, [a[0] + t * ab[0], a[1] + t * ab[1]])));
    }
    best
}

/// Midpoints and lengths of pieces (each at most `step` long) covering the front of the
/// closed loop `poly`: the parts of its segments with `s = p · e >= s_max - region`.
pub fn front_samples(poly: &[Vec2], e: Vec2, region: f64, step: f64) -> Vec<(Vec2, f64)> {
    let n = poly.len();
    let s_max = poly.iter().map(|p| dot(*p, e)).fold(f64::NEG_INFINITY, f64::max);
    let level = s_max - region;
    let mut out = Vec::new();
    if n < 2 || !s_max.is_finite() {
        return out;
    }
    let lerp = |a: Vec2, b: Vec2, t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (sa, sb) = (dot(a, e), dot(b, e));
        // Clip the segment to s >= level.
        let (p, q) = match (sa >= level, sb >= level) {
            (true, true) => (a, b),
            (false, false) => continue,
            (true, false) => (a, lerp(a, b, (sa - level) / (sa - sb))),
            (false, true) => (lerp(a, b, (level - sa) / (sb - sa)), b),
        };
        let len = norm(sub(q, p));
        if len <= 0.0 {
            continue;
        }
        let m = (len / step).ceil().max(1.0) as usize;
        for k in 0..m {
            out.push((lerp(p, q, (k as f64 + 0.5) / m as f64), len / m as f64));
        }
    }
    out
}

/// Front-shape distance of the closed outlines `a` and `b` over the part of each within
/// `region_mm` of its own foremost point along the die's exit axis. `None` when either
/// outline has fewer than three points.
pub fn front_distance(a: &[Vec2], b: &[Vec2], die: &Die, region_mm: f64) -> Option<FrontDistance> {
    if a.len() < 3 || b.len() < 3 {
        return None;
    }
    let e = die.exit_axis();
    let step = SAMPLE_STEP_W * die.width;
    let (mut sum, mut len, mut max) = (0.0, 0.0, 0.0f64);
    for (from, to) in [(a, b), (b, a)] {
        for (p, l) in front_samples(from, e, region_mm, step) {
            let d = distance_to_loop(p, to);
            sum += d * l;
            len += l;
            max = max.max(d);
        }
    }
    if len <= 0.0 {
        return None;
    }
    let mean = sum / len;
    Some(FrontDistance {
        mean_mm: mean,
        max_mm: max,
        mean_w: mean / die.width,
        max_w: max / die.width,
        region_mm,
    })
}
