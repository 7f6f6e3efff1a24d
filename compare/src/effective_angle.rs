//! Corner contact points, the effective outer angle psi_eff (Kim et al.; SPEC §5.4), the
//! circle-fit angle, and the corner-gap area (SPEC §5.5).

use crate::geometry::{
    cross, dot, fit_circle, norm, polyline_between, project_on_polyline, signed_area, sub,
};
use ecap_scene::{Die, Vec2};
use serde::{Deserialize, Serialize};

/// Where the billet's outer surface leaves the entry channel's outer wall and meets the
/// exit channel's floor, and the free surface between.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CornerContact {
    /// Last boundary point on the entry outer wall, going towards the corner.
    pub leave: Vec2,
    /// First boundary point on the exit outer wall (floor), going away from the corner.
    pub meet: Vec2,
    /// Distance of `leave` from the sharp outer corner along the entry wall, mm.
    pub d_entry_mm: f64,
    /// Distance of `meet` from the sharp outer corner along the exit wall, mm.
    pub d_exit_mm: f64,
    /// The boundary from `leave` to `meet` (both included).
    pub free_surface: Vec<Vec2>,
}

/// Finds the corner contact points on the deformed boundary loop `boundary`.
///
/// A boundary point is *on* a straight outer wall when its distance from the wall's line
/// is at most `contact_tol_mm` and it lies on the wall's side of the sharp outer corner.
/// `leave` = the point on the entry outer wall (`x = -W`) nearest the sharp corner
/// (smallest distance along that wall); `meet` = the point on the exit outer wall nearest
/// it. The free surface is the shorter way round the loop between them. `None` if either
/// wall has no point on it.
pub fn corner_contact(boundary: &[Vec2], die: &Die, contact_tol_mm: f64) -> Option<CornerContact> {
    let w = die.width;
    let corner = die.geometry().sharp_outer_corner_mm;
    let e = die.exit_axis();
    let n = die.exit_cross();
    let up = [0.0, 1.0];
    let tol = contact_tol_mm.max(0.0);
    let mut leave: Option<(usize, f64)> = None;
    let mut meet: Option<(usize, f64)> = None;
    for (i, p) in boundary.iter().enumerate() {
        let rel = sub(*p, corner);
        let d1 = dot(rel, up);
        if (p[0] + w).abs() <= tol && d1 >= -tol && leave.is_none_or(|(_, d)| d1 < d) {
            leave = Some((i, d1));
        }
        let d2 = dot(rel, e);
        if (dot(*p, n) - w).abs() <= tol && d2 >= -tol && meet.is_none_or(|(_, d)| d2 < d) {
            meet = Some((i, d2));
        }
    }
    let ((i1, d1), (i2, d2)) = (leave?, meet?);
    let len = boundary.len();
    let fwd = (i2 + len - i1) % len;
    let path: Vec<Vec2> = if fwd <= len - fwd {
        (0..=fwd).map(|k| boundary[(i1 + k) % len]).collect()
    } else {
        (0..=(len - fwd)).map(|k| boundary[(i1 + len - k) % len]).collect()
    };
    Some(CornerContact {
        leave: boundary[i1],
        meet: boundary[i2],
        d_entry_mm: d1.max(0.0),
        d_exit_mm: d2.max(0.0),
        free_surface: path,
    })
}

/// Effective outer angle (radians) of the Iwahashi die whose arc would end at mean
/// distance `d = (d_entry + d_exit) / 2` from the sharp outer corner (SPEC §5.4).
///
/// An Iwahashi arc ends `W cot((phi + psi)/2)` from the foot of the perpendicular from the
/// inner corner on each outer wall, the foot being `L = |corner - (-W, 0)|` from the sharp
/// corner, so `psi_eff = 2 atan(W / (L - d)) - phi`. For phi = 90° (`L = W`) this is the
/// SPEC's `R = sqrt(W² + (W - d)²)`, `psi_eff = 2 asin(W / R) - phi`.
pub fn effective_outer_angle(contact: &CornerContact, die: &Die) -> f64 {
    let w = die.width;
    let l = norm(sub(die.geometry().sharp_outer_corner_mm, [-w, 0.0]));
    let d = 0.5 * (contact.d_entry_mm + contact.d_exit_mm);
    2.0 * w.atan2(l - d) - die.phi
}

/// Angle (radians) the least-squares circle through the free surface subtends between
/// `leave` and `meet`; `None` with fewer than three free-surface points or a degenerate fit.
pub fn circle_fit_angle(contact: &CornerContact) -> Option<f64> {
    if contact.free_surface.len() < 3 {
        return None;
    }
    let (c, _) = fit_circle(&contact.free_surface)?;
    let (a, b) = (sub(contact.leave, c), sub(contact.meet, c));
    Some(cross(a, b).abs().atan2(dot(a, b)))
}

/// Corner-gap area (mm²): the area enclosed by the die's outer wall between the
/// projections of `leave` and `meet` on it and the billet's free surface between them
/// (shoelace formula of that closed polygon; the wall is sampled every 0.01 W on the
/// exact die surface).
pub fn corner_gap_area(contact: &CornerContact, die: &Die) -> f64 {
    let wall = exact_outer_wall(die, 0.01 * die.width);
    let (Some(sa), Some(sb)) =
        (project_on_polyline(&wall, contact.leave), project_on_polyline(&wall, contact.meet))
    else {
        return 0.0;
    };
    let mut poly = polyline_between(&wall, sa, sb);
    poly.extend(contact.free_surface.iter().rev().copied());
    signed_area(&poly).abs()
}

/// The die's outer wall near the corner as a fine polyline on the exact wall: the drawing
/// outline densified to steps of at most `step` mm, each point snapped to its closest wall
/// point (so the arc is exact to O(step²)).
fn exact_outer_wall(die: &Die, step: f64) -> Vec<Vec2> {
    let outline = &die.outline(3.0 * die.width)[0];
    let mut out = Vec::new();
    for w in outline.windows(2) {
        let n = (norm(sub(w[1], w[0])) / step).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = k as f64 / n as f64;
            let p = [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
            out.push(die.query(p).closest);
        }
    }
    if let Some(&last) = outline.last() {
        out.push(last);
    }
    out
}
