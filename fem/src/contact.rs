//! Frictionless node-to-rigid-surface penalty contact against signed-distance obstacles.
//!
//! Penetration `g = distance(x) > 0`, force on the node `-k g grad g`, tangent
//! `k (grad g (x) grad g + g grad grad g)` (the gradient of the penalty energy `k g^2 / 2`).
//! The penalty acts from `delta = gap_tol` outside the surface, `f = k (g + delta)`, so a
//! billet resting at zero gap has no free rigid-body mode at the first iterate and the
//! force is continuous where a node enters or leaves contact (a force `k gap_tol` jumping
//! on and off there stalled Newton at the first increment at 0.25 mm; a C1 quadratic
//! onset made lightly loaded wall nodes converge only linearly). `delta` is 1e-6 h.
//!
//! **The sharp inner corner** ([`DieContact`]). Inside the die's inner block the exact
//! signed distance is `min(d_entry, d_exit)`, the depths below the two inner walls. Its
//! gradient jumps across the corner's bisector, so a node that reaches the vertex is pushed
//! along one wall's normal or the other's depending on which side of the bisector the
//! iterate lands: there is no continuous equilibrium to converge to and Newton cycles until
//! the increment floor (fagan2012-psi45 at 0.25 mm stalled at 2.4 mm of stroke). The
//! contact law therefore replaces `min` by the C1 polynomial smooth minimum over a blend
//! length `l` (at most h/10):
//! `s = clamp(1/2 + (d_exit - d_entry) / 2l, 0, 1)`,
//! `g = s d_entry + (1 - s) d_exit - l s (1 - s)`,
//! `grad g = s n_entry + (1 - s) n_exit`, `grad grad g = -(n_entry - n_exit) (x) (n_entry - n_exit) / 2l`.
//! It equals the exact distance wherever `|d_entry - d_exit| >= l`, so it changes the
//! contact law only in a strip of width `l` about the bisector within reach of the vertex,
//! where the zero level set moves into the die by at most `l / 4` (the die stays sharp: the
//! scene and the SPH see the same vertex). The ECAP run leaves the blend off
//! (`ecap::VERTEX_BLEND_RATIO`): what stalled at the vertex was the two faults below, and
//! with them fixed the sharp `min` converges while a node in the blend strip stalled
//! other dies. The rest of the die uses `Die::query`'s distance
//! and closest point, with the normal taken from the wall the closest point lies on
//! (`(p - q) / d` loses digits as `d -> 0`: at 1e-7 mm from the wall its tangential part is
//! 1e-8 of a wall node's force, a residual floor just above the Newton tolerance that
//! drove psi45 at 0.25 mm to the increment floor), and the penalty's continuous onset
//! below.
//!
//! **The vertex against the billet's edges** ([`vertex_edge_penalty`]). Node-to-surface
//! contact cannot stop the die's vertex from cutting into the billet between two boundary
//! nodes, which crushes the corner element (inverted elements at 0.25 mm). The vertex is
//! therefore also a contact point against the billet's boundary edges: gap
//! `g = cross(a - v, b - v) / |b - a|` (the depth of `v` inside the edge `a -> b` of the
//! counter-clockwise boundary), penalty `k g` on the edge's nodes while the vertex projects
//! onto the edge and is less than half an element deep. The ECAP run does not use it:
//! with straight edges a mesh can wrap a sharp vertex only with a node on it, so the
//! check and the node-to-surface law together lock the corner as each node passes the
//! vertex (inverted corner elements at 1.25 and 0.625 mm). The blended vertex alone lets
//! the vertex cut an edge by at most the nodes' penetration plus the edge's sag.

use ecap_scene::vec2::{dot, norm, sub};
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

    /// The wall(s) of the obstacle within `reach` of `p`, for failure messages.
    fn walls_near(&self, p: Vec2, reach: f64) -> String {
        let q = self.query(p);
        if q.distance > -reach { format!("surface at distance {:.3e} mm", q.distance) } else { "none".into() }
    }
}

impl Obstacle for Die {
    fn query(&self, p: Vec2) -> WallQuery {
        Die::query(self, p)
    }
}

/// The die for the contact law: exact signed distance, with the sharp inner vertex's
/// `min` of the two wall depths replaced by a smooth minimum over `blend` mm (module header).
#[derive(Clone, Debug)]
pub struct DieContact {
    die: Die,
    blend: f64,
    /// Normal of the entry channel's inner wall, into the die.
    n_entry: Vec2,
    /// Normal of the exit channel's inner wall, into the die.
    n_exit: Vec2,
    /// Radius of the outer arc, mm.
    arc_radius: f64,
    /// The arc's ends on the entry and the exit outer walls (the sharp corner when psi = 0).
    arc_end_entry: Vec2,
    arc_end_exit: Vec2,
}

impl DieContact {
    /// The die with the vertex blend `blend` mm (0 or a filleted die: exact distance).
    pub fn new(die: Die, blend: f64) -> Self {
        let c = die.exit_cross();
        let blend = if die.r_inner > 0.0 { 0.0 } else { blend.max(0.0) };
        let g = die.geometry();
        DieContact {
            n_entry: [1.0, 0.0],
            n_exit: [-c[0], -c[1]],
            arc_radius: g.arc_radius_mm,
            arc_end_entry: g.arc_end_entry_mm,
            arc_end_exit: g.arc_end_exit_mm,
            die,
            blend,
        }
    }

    /// The blend length in mm.
    pub fn blend(&self) -> f64 {
        self.blend
    }

    /// The normal into the die of the straight wall or arc through `q`, `None` at a
    /// vertex where two pieces meet at an angle.
    fn wall_normal(&self, q: Vec2) -> Option<Vec2> {
        let w = self.die.width;
        let tol = 1e-9 * w;
        let (e, c) = (self.die.exit_axis(), self.die.exit_cross());
        let (along, across) = (dot(q, e), dot(q, c));
        // The arc's ends are kinks: a node inside the die beyond one lies in the fan whose
        // distance is to the end point itself, so its normal is the geometric `(p - q) / d`
        // (taking the wall's there put a force that is not the distance's gradient under
        // node 0 at the arc's end, and Newton crept along the wall until the increment floor).
        if self.die.psi > 0.0
            && [self.arc_end_entry, self.arc_end_exit].iter().any(|&v| norm(sub(q, v)) < tol)
        {
            return None;
        }
        let mut normals: Vec<Vec2> = Vec::with_capacity(2);
        if q[0].abs() < tol && q[1] >= -tol {
            normals.push([1.0, 0.0]);
        }
        // The outer walls only from the arc's ends on: within `tol` of a wall's line but on
        // the arc (up to sqrt(2 R tol) from its end), the arc's normal is the right one, and
        // taking the wall's there made the force jump under node 0 at the arc's end.
        let [end_entry, end_exit] = [self.arc_end_entry, self.arc_end_exit];
        if (q[0] + w).abs() < tol && q[1] >= end_entry[1] - tol {
            normals.push([-1.0, 0.0]);
        }
        if across.abs() < tol && along >= -tol {
            normals.push([-c[0], -c[1]]);
        }
        if (across - w).abs() < tol && along >= dot(end_exit, e) - tol {
            normals.push(c);
        }
        let r = self.arc_radius;
        if self.die.psi > 0.0 && normals.is_empty() && (norm(q) - r).abs() < tol {
            normals.push([q[0] / r, q[1] / r]);
        }
        let first = *normals.first()?;
        normals.iter().all(|n| dot(*n, first) > 1.0 - 1e-9).then_some(first)
    }

    /// Depths below the two inner walls (the vertex is the origin) and the blend weight,
    /// `None` outside the vertex's blend zone (where the exact distance is used).
    fn vertex_zone(&self, p: Vec2) -> Option<(f64, f64, f64)> {
        let l = self.blend;
        if l <= 0.0 || norm(p) > 0.25 * self.die.width {
            return None;
        }
        let (a, b) = (dot(p, self.n_entry), dot(p, self.n_exit));
        if a <= -l || b <= -l {
            return None;
        }
        let s = (0.5 + 0.5 * (b - a) / l).clamp(0.0, 1.0);
        Some((a, b, s))
    }
}

impl Obstacle for DieContact {
    fn query(&self, p: Vec2) -> WallQuery {
        let Some((a, b, s)) = self.vertex_zone(p) else {
            let mut q = self.die.query(p);
            if let Some(n) = self.wall_normal(q.closest) {
                q.normal = n;
            }
            return q;
        };
        // Smooth minimum of the two depths and its gradient (module header).
        let g = s * a + (1.0 - s) * b - self.blend * s * (1.0 - s);
        let n = [
            s * self.n_entry[0] + (1.0 - s) * self.n_exit[0],
            s * self.n_entry[1] + (1.0 - s) * self.n_exit[1],
        ];
        let nn = dot(n, n).max(f64::MIN_POSITIVE);
        WallQuery { distance: g, closest: [p[0] - g * n[0] / nn, p[1] - g * n[1] / nn], normal: n }
    }

    fn normal_gradient(&self, p: Vec2, step: f64) -> [[f64; 2]; 2] {
        match self.vertex_zone(p) {
            Some((_, _, s)) if s > 0.0 && s < 1.0 => {
                // grad grad g = -(n_entry - n_exit) (x) (n_entry - n_exit) / 2l.
                let m = sub(self.n_entry, self.n_exit);
                let c = -0.5 / self.blend;
                [[c * m[0] * m[0], c * m[0] * m[1]], [c * m[1] * m[0], c * m[1] * m[1]]]
            }
            Some(_) => [[0.0; 2]; 2],
            // The die's own central differences (the trait's default).
            None => Obstacle::normal_gradient(&self.die, p, step),
        }
    }

    fn walls_near(&self, p: Vec2, reach: f64) -> String {
        let w = self.die.width;
        let (a, b) = (dot(p, self.n_entry), dot(p, self.n_exit));
        let e = self.die.exit_axis();
        let c = self.die.exit_cross();
        let mut walls = Vec::new();
        if a > -reach && p[1] >= -reach {
            walls.push(format!("entry inner wall (depth {a:.3e} mm)"));
        }
        if b > -reach && dot(p, e) >= -reach {
            walls.push(format!("exit inner wall (depth {b:.3e} mm)"));
        }
        if norm(p) < reach.max(self.blend) {
            walls.push("inner corner vertex".into());
        }
        let q = self.die.query(p);
        let outer = p[0] < -0.5 * w || dot(p, c) > 0.5 * w;
        if outer && q.distance > -reach {
            walls.push(format!(
                "outer wall at [{:.4}, {:.4}] (depth {:.3e} mm)",
                q.closest[0], q.closest[1], q.distance
            ));
        }
        if walls.is_empty() { "no wall within reach".into() } else { walls.join(", ") }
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

/// Penalty contribution of one node against one obstacle: penetration, force (to add to
/// the residual) and its 2x2 tangent, `None` when the node is clear of the obstacle.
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
    // f = k (g + delta) grad g, K = k (grad g (x) grad g + (g + delta) grad grad g).
    let p = d + gap_tol;
    let force = [k * p * n[0], k * p * n[1]];
    let mut t = [[k * n[0] * n[0], k * n[0] * n[1]], [k * n[1] * n[0], k * n[1] * n[1]]];
    if d > gap_tol {
        let dn = obstacle.normal_gradient(x, 1e-4 * d.max(gap_tol));
        for i in 0..2 {
            for j in 0..2 {
                t[i][j] += k * p * dn[i][j];
            }
        }
    }
    Some((d, force, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blended gap is C1 across the bisector, exact outside the blend strip, and its
    /// normal gradient matches central differences of the normal.
    #[test]
    fn vertex_blend_is_smooth_and_exact_outside_the_strip() {
        let die = Die::new(12.5, 90f64.to_radians(), 45f64.to_radians(), 0.0);
        let l = 0.025;
        let c = DieContact::new(die.clone(), l);
        // Outside the strip: the exact distance.
        for p in [[0.01, 0.05], [0.05, 0.01], [-0.3, 2.0], [3.0, -0.2], [-6.0, -6.0]] {
            let (a, b) = (c.query(p), die.query(p));
            assert!((a.distance - b.distance).abs() < 1e-12, "{p:?}: {a:?} vs {b:?}");
        }
        // Across the bisector the gap and its gradient are continuous.
        let eps = 1e-9;
        for t in [0.0, 0.004, 0.02] {
            let (lo, hi) = (c.query([t + eps, t]), c.query([t, t + eps]));
            assert!((lo.distance - hi.distance).abs() < 1e-8);
            assert!(norm(sub(lo.normal, hi.normal)) < 1e-6, "{t}: {lo:?} {hi:?}");
        }
        // Analytic normal gradient against central differences inside the strip.
        let p = [0.011, 0.004];
        let an = c.normal_gradient(p, 1e-6);
        let mut fd = [[0.0; 2]; 2];
        for j in 0..2 {
            let (mut pp, mut pm) = (p, p);
            pp[j] += 1e-7;
            pm[j] -= 1e-7;
            for i in 0..2 {
                fd[i][j] = (c.query(pp).normal[i] - c.query(pm).normal[i]) / 2e-7;
            }
        }
        for i in 0..2 {
            for j in 0..2 {
                assert!((an[i][j] - fd[i][j]).abs() < 1e-5 * (1.0 / l), "{an:?} vs {fd:?}");
            }
        }
        // The zero level set moves into the die by at most l / 4 on the bisector.
        let g0 = c.query([0.0, 0.0]).distance;
        assert!((g0 + 0.25 * l).abs() < 1e-12, "{g0}");
    }
}

/// Gap of a rigid vertex `v` against the boundary edge `a -> b` of a counter-clockwise
/// loop, `g = cross(a - v, b - v) / |b - a|` (> 0: the vertex is inside the body), the
/// position `xi` of its projection along the edge, and `dg/d(a, b)`.
fn vertex_gap(v: Vec2, a: Vec2, b: Vec2) -> (f64, f64, [f64; 4]) {
    let (pa, pb) = (sub(a, v), sub(b, v));
    let d = sub(b, a);
    let l = norm(d);
    let t = [d[0] / l, d[1] / l];
    let area = pa[0] * pb[1] - pa[1] * pb[0];
    let g = area / l;
    let xi = -dot(pa, t) / l;
    // dA/da = (pb_y, -pb_x), dA/db = (-pa_y, pa_x), dl/da = -t, dl/db = t.
    let grad = [
        pb[1] / l + g * t[0] / l,
        -pb[0] / l + g * t[1] / l,
        -pa[1] / l - g * t[0] / l,
        pa[0] / l - g * t[1] / l,
    ];
    (g, xi, grad)
}

/// Penalty of a rigid die vertex `v` against a boundary edge `a -> b` of the body (the
/// segment-based half of the sharp-corner treatment, module header): active when the
/// vertex is inside the body by less than `reach` and projects onto the edge. Returns the
/// gap, the nodal forces `k g dg/dx` (to add to the residual of `a`, `b`) and the 4x4
/// tangent `k (dg (x) dg + g d2g)`, with `d2g` by central differences of the gradient.
pub fn vertex_edge_penalty(
    v: Vec2,
    a: Vec2,
    b: Vec2,
    k: f64,
    reach: f64,
) -> Option<(f64, [f64; 4], [[f64; 4]; 4])> {
    let (g, xi, dg) = vertex_gap(v, a, b);
    if !(g > 0.0 && g < reach && (0.0..=1.0).contains(&xi)) {
        return None;
    }
    let force = dg.map(|x| k * g * x);
    let step = 1e-6 * norm(sub(b, a));
    let mut t = [[0.0; 4]; 4];
    for j in 0..4 {
        let (mut ap, mut bp, mut am, mut bm) = (a, b, a, b);
        if j < 2 {
            ap[j] += step;
            am[j] -= step;
        } else {
            bp[j - 2] += step;
            bm[j - 2] -= step;
        }
        let (_, _, gp) = vertex_gap(v, ap, bp);
        let (_, _, gm) = vertex_gap(v, am, bm);
        for i in 0..4 {
            t[i][j] = k * (dg[i] * dg[j] + g * (gp[i] - gm[i]) / (2.0 * step));
        }
    }
    Some((g, force, t))
}

#[cfg(test)]
mod vertex_tests {
    use super::*;

    /// The vertex-edge force is the gradient of the penalty energy `k g^2 / 2`, and its
    /// tangent the derivative of the force (central differences).
    #[test]
    fn vertex_edge_force_and_tangent_match_finite_differences() {
        let (v, a, b, k) = ([0.0, 0.0], [0.3, 0.05], [-0.2, 0.04], 1e5);
        let (g, f, t) = vertex_edge_penalty(v, a, b, k, 1.0).unwrap();
        assert!(g > 0.0);
        let energy = |x: [f64; 4]| {
            let (g, _, _) = vertex_gap(v, [x[0], x[1]], [x[2], x[3]]);
            0.5 * k * g * g
        };
        let force = |x: [f64; 4]| vertex_edge_penalty(v, [x[0], x[1]], [x[2], x[3]], k, 1.0).unwrap().1;
        let x0 = [a[0], a[1], b[0], b[1]];
        let h = 1e-6;
        for j in 0..4 {
            let (mut xp, mut xm) = (x0, x0);
            xp[j] += h;
            xm[j] -= h;
            let fd = (energy(xp) - energy(xm)) / (2.0 * h);
            assert!((fd - f[j]).abs() < 1e-6 * k * g, "force {j}: {fd} vs {}", f[j]);
            let (fp, fm) = (force(xp), force(xm));
            for i in 0..4 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!((fd - t[i][j]).abs() < 1e-4 * k, "tangent {i}{j}: {fd} vs {}", t[i][j]);
            }
        }
        // Outside the body (edge reversed) or beyond the edge's ends: no contact.
        assert!(vertex_edge_penalty(v, b, a, k, 1.0).is_none());
        assert!(vertex_edge_penalty([1.0, 0.0], a, b, k, 1.0).is_none());
    }
}
