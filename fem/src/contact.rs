//! Frictionless node-to-rigid-surface penalty contact against signed-distance obstacles.
//!
//! Penetration `d = distance(x) > 0`, force on the node `-k d n`, tangent
//! `k (n (x) n + d dn/dx)`. Nodes within `gap_tol` of the surface are active with the same
//! law, so a billet resting at zero gap has no free rigid-body mode at the first iterate.

use ecap_scene::{Die, Vec2, WallQuery};

/// A rigid obstacle described by its signed distance (negative on the material side).
pub trait Obstacle: Sync {
    /// Signed distance, closest point and outward normal (into the obstacle) at `p`.
    fn query(&self, p: Vec2) -> WallQuery;

    /// Gradient of the normal `dn_i/dx_j` at `p` (central differences by default).
    fn normal_gradient(&self, p: Vec2, step: f64) -> [[f64; 2]; 2] {
        let mut g = [[0.0; 2]; 2];
        for j in 0..2 {
            let mut pp = p;
            let mut pm = p;
            pp[j] += step;
            pm[j] -= step;
            let np = self.query(pp).normal;
            let nm = self.query(pm).normal;
            for i in 0..2 {
                g[i][j] = (np[i] - nm[i]) / (2.0 * step);
            }
        }
        g
    }
}

impl Obstacle for Die {
    fn query(&self, p: Vec2) -> WallQuery {
        Die::query(self, p)
    }
}

/// A rigid flat wall: the half-plane `(p - point) . normal > 0` is the obstacle.
#[derive(Clone, Copy, Debug)]
pub struct FlatWall {
    /// A point on the wall, mm.
    pub point: Vec2,
    /// Unit normal pointing into the wall.
    pub normal: Vec2,
}

impl FlatWall {
    /// A wall through `point` with normal `normal` (normalised here).
    pub fn new(point: Vec2, normal: Vec2) -> Self {
        let l = normal[0].hypot(normal[1]);
        FlatWall { point, normal: [normal[0] / l, normal[1] / l] }
    }
}

impl Obstacle for FlatWall {
    fn query(&self, p: Vec2) -> WallQuery {
        let d = (p[0] - self.point[0]) * self.normal[0] + (p[1] - self.point[1]) * self.normal[1];
        WallQuery {
            distance: d,
            closest: [p[0] - d * self.normal[0], p[1] - d * self.normal[1]],
            normal: self.normal,
        }
    }

    fn normal_gradient(&self, _: Vec2, _: f64) -> [[f64; 2]; 2] {
        [[0.0; 2]; 2]
    }
}

/// Penalty contribution of one node against one obstacle: force (to add to the residual)
/// and its 2x2 tangent, `None` when the node is clear of the obstacle.
pub fn penalty(
    obstacle: &dyn Obstacle,
    x: Vec2,
    k: f64,
    gap_tol: f64,
) -> Option<(f64, [f64; 2], [[f64; 2]; 2])> {
    let q = obstacle.query(x);
    if q.distance.is_nan() || q.distance <= -gap_tol {
        return None;
    }
    let d = q.distance;
    let n = q.normal;
    let force = [k * d * n[0], k * d * n[1]];
    let mut t = [[k * n[0] * n[0], k * n[0] * n[1]], [k * n[1] * n[0], k * n[1] * n[1]]];
    if d > gap_tol {
        let dn = obstacle.normal_gradient(x, 1e-4 * d.max(gap_tol));
        for i in 0..2 {
            for j in 0..2 {
                t[i][j] += k * d * dn[i][j];
            }
        }
    }
    Some((d, force, t))
}
