//! The rigid ECAP die as an exact signed-distance function (SPEC §1).
//!
//! Entry channel `-W <= x <= 0`, `y >= 0`; exit channel along `e = (sin phi, cos phi)`
//! (phi = 90°: `+x`, `-W <= y <= 0`). The outer corner is the Iwahashi et al. (1996)
//! construction: a circular arc centred on the inner corner, `R = W / sin((phi + psi)/2)`,
//! subtending `psi` symmetrically about the corner bisector, the outer walls running
//! straight to its ends. An optional fillet of radius `r_inner` rounds the inner corner.
//!
//! Sign convention: the distance is negative inside the channels (where material may be)
//! and positive inside the die; the normal is the gradient, pointing out of the channel
//! into the wall.

pub use crate::vec2::Vec2;
use crate::vec2::{add, cross, dot, norm, scale, sub};
use serde::Serialize;

/// One smooth piece of the die wall.
#[derive(Clone, Copy, Debug)]
enum Piece {
    /// `origin + t * dir`, `t >= 0`; `normal` points into the die.
    Ray { origin: Vec2, dir: Vec2, normal: Vec2 },
    /// Arc of `centre`, `radius` between polar angles `mid ± half` (radians);
    /// `die_outside` is true when the die lies outside the circle (the outer arc).
    Arc { centre: Vec2, radius: f64, mid: f64, half: f64, die_outside: bool },
}

impl Piece {
    /// Closest point on the piece and the wall normal (into the die) there.
    fn closest(&self, p: Vec2) -> (Vec2, Vec2) {
        match *self {
            Piece::Ray { origin, dir, normal } => {
                let t = dot(sub(p, origin), dir).max(0.0);
                (add(origin, scale(dir, t)), normal)
            }
            Piece::Arc { centre, radius, mid, half, die_outside } => {
                let d = sub(p, centre);
                let ang = if norm(d) > 0.0 { d[1].atan2(d[0]) } else { mid };
                let rel = wrap_angle(ang - mid).clamp(-half, half);
                let a = mid + rel;
                let radial = [a.cos(), a.sin()];
                let q = add(centre, scale(radial, radius));
                let n = if die_outside { radial } else { scale(radial, -1.0) };
                (q, n)
            }
        }
    }
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = a % two_pi;
    if a > std::f64::consts::PI {
        a -= two_pi;
    } else if a < -std::f64::consts::PI {
        a += two_pi;
    }
    a
}

/// Result of a closest-point query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallQuery {
    /// Signed distance in mm: negative inside the channels, positive inside the die.
    pub distance: f64,
    /// Closest point on the die wall.
    pub closest: Vec2,
    /// Unit outward normal (out of the channel, into the die) at the query point.
    pub normal: Vec2,
}

/// The rigid die: channel width, channel angle, Iwahashi outer angle, inner fillet.
#[derive(Clone, Debug)]
pub struct Die {
    /// Channel width `W` in mm.
    pub width: f64,
    /// Channel angle `phi` in radians.
    pub phi: f64,
    /// Outer corner angle `psi` in radians.
    pub psi: f64,
    /// Inner corner fillet radius in mm (0: sharp).
    pub r_inner: f64,
    pieces: Vec<Piece>,
    exit_dir: Vec2,
    exit_normal: Vec2,
    bisector: Vec2,
    outer_corner: Vec2,
    arc_radius: f64,
    arc_ends: [Vec2; 2],
    fillet: Option<(Vec2, Vec2, Vec2)>,
}

/// Derived geometry printed by `ecap-bench check` and used by the metrics.
#[derive(Clone, Debug, Serialize)]
pub struct DieGeometry {
    /// Arc radius `R` in mm.
    pub arc_radius_mm: f64,
    /// Arc end on the entry channel's outer wall.
    pub arc_end_entry_mm: Vec2,
    /// Arc end on the exit channel's outer wall.
    pub arc_end_exit_mm: Vec2,
    /// The sharp outer corner (intersection of the outer walls).
    pub sharp_outer_corner_mm: Vec2,
    /// Unit vector along the exit channel, pointing downstream.
    pub exit_axis: Vec2,
}

impl Die {
    /// Builds the die; angles in radians. Callers validate the ranges (see `case`).
    pub fn new(width: f64, phi: f64, psi: f64, r_inner: f64) -> Self {
        let w = width;
        let entry_dir = [0.0, 1.0];
        let exit_dir = [phi.sin(), phi.cos()];
        // Unit normal from the exit inner wall into the exit channel.
        let exit_normal = [phi.cos(), -phi.sin()];
        // Outer corner: x = -W meets the exit outer line W*n + s*e.
        let s = (-w - w * exit_normal[0]) / exit_dir[0].max(f64::MIN_POSITIVE);
        let outer_corner = if exit_dir[0].abs() > 1e-12 {
            add(scale(exit_normal, w), scale(exit_dir, s))
        } else {
            [-w, 0.0]
        };
        let bisector = scale(outer_corner, 1.0 / norm(outer_corner));
        let half_sum = 0.5 * (phi + psi);
        let arc_radius = w / half_sum.sin();
        // Arc ends: along each outer wall, W cot((phi+psi)/2) from the foot of the
        // perpendicular dropped from the inner corner.
        let along = w / half_sum.tan();
        let foot_entry = [-w, 0.0];
        let to_corner_entry = {
            let d = sub(outer_corner, foot_entry);
            scale(d, 1.0 / norm(d))
        };
        let foot_exit = scale(exit_normal, w);
        let to_corner_exit = {
            let d = sub(outer_corner, foot_exit);
            scale(d, 1.0 / norm(d))
        };
        let arc_entry = add(foot_entry, scale(to_corner_entry, along));
        let arc_exit = add(foot_exit, scale(to_corner_exit, along));

        let mut pieces = Vec::with_capacity(6);
        // Inner walls, with the optional fillet (centre on the die-side bisector).
        let fillet = if r_inner > 0.0 {
            let t = r_inner / (0.5 * phi).tan();
            let t1 = scale(entry_dir, t);
            let t2 = scale(exit_dir, t);
            let inner_bis = {
                let d = add(entry_dir, exit_dir);
                scale(d, 1.0 / norm(d))
            };
            let c = scale(inner_bis, r_inner / (0.5 * phi).sin());
            Some((t1, t2, c))
        } else {
            None
        };
        let (t1, t2) = fillet.map_or(([0.0, 0.0], [0.0, 0.0]), |(a, b, _)| (a, b));
        pieces.push(Piece::Ray { origin: t1, dir: entry_dir, normal: [1.0, 0.0] });
        pieces.push(Piece::Ray { origin: t2, dir: exit_dir, normal: scale(exit_normal, -1.0) });
        if let Some((t1, t2, c)) = fillet {
            let a1 = sub(t1, c);
            let a2 = sub(t2, c);
            let ang1 = a1[1].atan2(a1[0]);
            let half = 0.5 * wrap_angle(a2[1].atan2(a2[0]) - ang1).abs();
            let mid_dir = scale(c, -1.0);
            pieces.push(Piece::Arc {
                centre: c,
                radius: r_inner,
                mid: mid_dir[1].atan2(mid_dir[0]),
                half,
                die_outside: false,
            });
        }
        // Outer walls and the Iwahashi arc.
        pieces.push(Piece::Ray { origin: arc_entry, dir: entry_dir, normal: [-1.0, 0.0] });
        pieces.push(Piece::Ray { origin: arc_exit, dir: exit_dir, normal: exit_normal });
        if psi > 0.0 {
            pieces.push(Piece::Arc {
                centre: [0.0, 0.0],
                radius: arc_radius,
                mid: bisector[1].atan2(bisector[0]),
                half: 0.5 * psi,
                die_outside: true,
            });
        }
        Die {
            width: w,
            phi,
            psi,
            r_inner,
            pieces,
            exit_dir,
            exit_normal,
            bisector,
            outer_corner,
            arc_radius,
            arc_ends: [arc_entry, arc_exit],
            fillet,
        }
    }

    /// The derived geometry (arc radius and ends, sharp corner, exit axis).
    pub fn geometry(&self) -> DieGeometry {
        DieGeometry {
            arc_radius_mm: self.arc_radius,
            arc_end_entry_mm: self.arc_ends[0],
            arc_end_exit_mm: self.arc_ends[1],
            sharp_outer_corner_mm: self.outer_corner,
            exit_axis: self.exit_dir,
        }
    }

    /// Unit vector along the exit channel (downstream).
    pub fn exit_axis(&self) -> Vec2 {
        self.exit_dir
    }

    /// Unit vector across the exit channel, from its inner wall towards its outer wall.
    pub fn exit_cross(&self) -> Vec2 {
        self.exit_normal
    }

    /// Whether `p` lies inside the channels (closed set).
    pub fn contains(&self, p: Vec2) -> bool {
        let w = self.width;
        let side = cross(self.bisector, p);
        let entry_side = side <= 0.0;
        let in_entry = entry_side && p[0] >= -w && p[0] <= 0.0;
        let d_exit = dot(p, self.exit_normal);
        let in_exit = !entry_side && d_exit >= 0.0 && d_exit <= w;
        let mut inside = in_entry || in_exit;
        if inside && self.psi > 0.0 {
            // Cut the cap between the arc and the sharp corner.
            let r = norm(p);
            if r > self.arc_radius {
                let ang = wrap_angle(p[1].atan2(p[0]) - self.bisector[1].atan2(self.bisector[0]));
                if ang.abs() <= 0.5 * self.psi {
                    inside = false;
                }
            }
        }
        if !inside && let Some((t1, t2, c)) = self.fillet {
            // Die material removed by the fillet: quadrilateral O-T1-C-T2 outside the circle.
            let in_quad = cross(t1, p) <= 0.0
                && cross(sub(c, t1), sub(p, t1)) <= 0.0
                && cross(sub(t2, c), sub(p, c)) <= 0.0
                && cross(scale(t2, -1.0), sub(p, t2)) <= 0.0;
            let in_quad_ccw = cross(t1, p) >= 0.0
                && cross(sub(c, t1), sub(p, t1)) >= 0.0
                && cross(sub(t2, c), sub(p, c)) >= 0.0
                && cross(scale(t2, -1.0), sub(p, t2)) >= 0.0;
            if (in_quad || in_quad_ccw) && norm(sub(p, c)) >= self.r_inner {
                inside = true;
            }
        }
        inside
    }

    /// Signed distance, closest wall point and outward normal at `p`.
    pub fn query(&self, p: Vec2) -> WallQuery {
        let mut best = (f64::INFINITY, [0.0, 0.0], [0.0, 0.0]);
        for piece in &self.pieces {
            let (q, n) = piece.closest(p);
            let d = norm(sub(p, q));
            if d < best.0 {
                best = (d, q, n);
            }
        }
        let (d, q, wall_normal) = best;
        let inside = self.contains(p);
        let sign = if inside { -1.0 } else { 1.0 };
        let normal = if d > 1e-12 * self.width { scale(sub(p, q), sign / d) } else { wall_normal };
        WallQuery { distance: sign * d, closest: q, normal }
    }

    /// Signed distance only (negative inside the channels).
    pub fn distance(&self, p: Vec2) -> f64 {
        self.query(p).distance
    }

    /// The die walls as polylines for drawing, clipped to `extent` mm from the corner.
    pub fn outline(&self, extent: f64) -> Vec<Vec<Vec2>> {
        let w = self.width;
        let mut outer = vec![[-w, extent]];
        outer.extend(arc_points([0.0, 0.0], self.arc_radius, self.arc_ends[0], self.arc_ends[1], self.psi));
        outer.push(add(scale(self.exit_normal, w), scale(self.exit_dir, extent)));
        let mut inner = vec![[0.0, extent]];
        match self.fillet {
            Some((t1, t2, c)) => {
                let a1 = sub(t1, c);
                let a2 = sub(t2, c);
                let n = 16;
                let start = a1[1].atan2(a1[0]);
                let sweep = wrap_angle(a2[1].atan2(a2[0]) - start);
                for i in 0..=n {
                    let a = start + sweep * i as f64 / n as f64;
                    inner.push(add(c, [self.r_inner * a.cos(), self.r_inner * a.sin()]));
                }
            }
            None => inner.push([0.0, 0.0]),
        }
        inner.push(scale(self.exit_dir, extent));
        vec![outer, inner]
    }
}

fn arc_points(centre: Vec2, r: f64, from: Vec2, to: Vec2, sweep_abs: f64) -> Vec<Vec2> {
    if sweep_abs <= 0.0 {
        return vec![from];
    }
    let a0 = sub(from, centre);
    let a1 = sub(to, centre);
    let start = a0[1].atan2(a0[0]);
    let sweep = wrap_angle(a1[1].atan2(a1[0]) - start);
    let n = 24;
    (0..=n)
        .map(|i| {
            let a = start + sweep * i as f64 / n as f64;
            add(centre, [r * a.cos(), r * a.sin()])
        })
        .collect()
}

/// The piston: a rigid horizontal segment across the entry channel at height `y` (mm).
#[derive(Clone, Copy, Debug)]
pub struct Piston {
    /// Current height of the piston face in mm.
    pub y: f64,
}

impl Piston {
    /// Signed distance of `p` from the piston face: negative below it (in the billet).
    pub fn distance(&self, p: Vec2) -> f64 {
        p[1] - self.y
    }

    /// Outward normal of the piston contact (out of the billet, into the piston).
    pub fn normal(&self) -> Vec2 {
        [0.0, 1.0]
    }
}
