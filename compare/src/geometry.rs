//! Small planar geometry used by the metrics: polygons, polylines, line and circle fits.

use ecap_scene::Vec2;

pub use ecap_scene::vec2::{cross, dot, norm, sub};

/// Signed area of a closed polygon (shoelace; positive when counter-clockwise), mm².
pub fn signed_area(poly: &[Vec2]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    0.5 * (0..n).map(|i| cross(poly[i], poly[(i + 1) % n])).sum::<f64>()
}

/// Whether `p` lies inside the closed polygon (even–odd rule; points on an edge may go
/// either way).
pub fn point_in_polygon(p: Vec2, poly: &[Vec2]) -> bool {
    let n = poly.len();
    if n < 3 {
        return false;
    }
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// A polygon with a row-bucketed edge list, for many point-in-polygon queries.
pub struct PolygonIndex {
    y0: f64,
    dy: f64,
    rows: Vec<Vec<(Vec2, Vec2)>>,
}

impl PolygonIndex {
    /// Indexes `poly` into about `sqrt(n)` horizontal bands.
    pub fn new(poly: &[Vec2]) -> Self {
        let n = poly.len();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in poly {
            lo = lo.min(p[1]);
            hi = hi.max(p[1]);
        }
        let nrows = ((n as f64).sqrt().ceil() as usize).max(1);
        let dy = ((hi - lo) / nrows as f64).max(1e-12);
        let mut rows = vec![Vec::new(); if n >= 3 { nrows } else { 0 }];
        if n >= 3 {
            for i in 0..n {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let r0 = (((a[1].min(b[1]) - lo) / dy).floor().max(0.0) as usize).min(nrows - 1);
                let r1 = (((a[1].max(b[1]) - lo) / dy).floor().max(0.0) as usize).min(nrows - 1);
                for row in &mut rows[r0..=r1] {
                    row.push((a, b));
                }
            }
        }
        PolygonIndex { y0: lo, dy, rows }
    }

    /// Whether `p` lies inside (even–odd rule).
    pub fn contains(&self, p: Vec2) -> bool {
        if self.rows.is_empty() {
            return false;
        }
        let r = (p[1] - self.y0) / self.dy;
        if r < 0.0 || r > self.rows.len() as f64 {
            return false;
        }
        let row = &self.rows[(r.floor() as usize).min(self.rows.len() - 1)];
        let mut inside = false;
        for &(a, b) in row {
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                if p[0] < x {
                    inside = !inside;
                }
            }
        }
        inside
    }
}

/// Total-least-squares line through points: centroid and unit direction (principal axis).
pub fn fit_line(pts: &[Vec2]) -> Option<(Vec2, Vec2)> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let c = [pts.iter().map(|p| p[0]).sum::<f64>() / n, pts.iter().map(|p| p[1]).sum::<f64>() / n];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let d = sub(*p, c);
        sxx += d[0] * d[0];
        sxy += d[0] * d[1];
        syy += d[1] * d[1];
    }
    if sxx + syy <= 0.0 {
        return None;
    }
    // Principal direction of the 2x2 scatter matrix.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    Some((c, [theta.cos(), theta.sin()]))
}

/// Algebraic (Kåsa) least-squares circle through points: centre and radius.
pub fn fit_circle(pts: &[Vec2]) -> Option<(Vec2, f64)> {
    if pts.len() < 3 {
        return None;
    }
    // Centred coordinates for conditioning; solve for (a, b, c) in x² + y² = 2ax + 2by + c.
    let n = pts.len() as f64;
    let m = [pts.iter().map(|p| p[0]).sum::<f64>() / n, pts.iter().map(|p| p[1]).sum::<f64>() / n];
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    for p in pts {
        let d = sub(*p, m);
        let row = nalgebra::Vector3::new(2.0 * d[0], 2.0 * d[1], 1.0);
        ata += row * row.transpose();
        atb += row * (d[0] * d[0] + d[1] * d[1]);
    }
    let sol = ata.lu().solve(&atb)?;
    let r2 = sol[2] + sol[0] * sol[0] + sol[1] * sol[1];
    if r2.is_nan() || r2 <= 0.0 || !r2.is_finite() {
        return None;
    }
    Some(([m[0] + sol[0], m[1] + sol[1]], r2.sqrt()))
}

/// Arc-length parameter of the point of `line` closest to `p`.
pub fn project_on_polyline(line: &[Vec2], p: Vec2) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    let mut s0 = 0.0;
    for w in line.windows(2) {
        let d = sub(w[1], w[0]);
        let len = norm(d);
        let t = if len > 0.0 { (dot(sub(p, w[0]), d) / (len * len)).clamp(0.0, 1.0) } else { 0.0 };
        let q = [w[0][0] + t * d[0], w[0][1] + t * d[1]];
        let dist = norm(sub(p, q));
        if best.is_none_or(|(bd, _)| dist < bd) {
            best = Some((dist, s0 + t * len));
        }
        s0 += len;
    }
    best.map(|(_, s)| s)
}

/// The part of `line` between arc-length parameters `s_a` and `s_b` (either order), with
/// interpolated end points, in the direction from `s_a` to `s_b`.
pub fn polyline_between(line: &[Vec2], s_a: f64, s_b: f64) -> Vec<Vec2> {
    let (lo, hi) = (s_a.min(s_b), s_a.max(s_b));
    let at = |s: f64| -> Vec2 {
        let mut s0 = 0.0;
        for w in line.windows(2) {
            let len = norm(sub(w[1], w[0]));
            if s <= s0 + len || len == 0.0 && s <= s0 {
                let t = if len > 0.0 { ((s - s0) / len).clamp(0.0, 1.0) } else { 0.0 };
                return [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
            }
            s0 += len;
        }
        *line.last().unwrap_or(&[0.0, 0.0])
    };
    let mut out = vec![at(lo)];
    let mut s0 = 0.0;
    for w in line.windows(2) {
        s0 += norm(sub(w[1], w[0]));
        if s0 > lo && s0 < hi {
            out.push(w[1]);
        }
    }
    out.push(at(hi));
    if s_a > s_b {
        out.reverse();
    }
    out
}

/// Sorted 1D values grouped into clusters wherever consecutive values differ by more than
/// `gap`; returns the index lists (into `values`) of each cluster, in ascending order.
pub fn cluster_1d(values: &[f64], gap: f64) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..values.len()).filter(|&i| values[i].is_finite()).collect();
    idx.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for i in idx {
        if values[i] - last > gap || out.is_empty() {
            out.push(Vec::new());
        }
        last = values[i];
        out.last_mut().expect("pushed above").push(i);
    }
    out
}

/// The closed counter-clockwise loop `poly` moved outward by `d` (each vertex along the
/// bisector of its two edge normals, mitre length capped at `2d`).
pub fn offset_loop(poly: &[Vec2], d: f64) -> Vec<Vec2> {
    let n = poly.len();
    if n < 3 || d == 0.0 {
        return poly.to_vec();
    }
    let normal = |a: Vec2, b: Vec2| -> Option<Vec2> {
        let e = sub(b, a);
        let l = norm(e);
        (l > 0.0).then(|| [e[1] / l, -e[0] / l])
    };
    (0..n)
        .map(|i| {
            let (prev, p, next) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
            let (n1, n2) = (normal(prev, p), normal(p, next));
            let nv = match (n1, n2) {
                (Some(a), Some(b)) => [a[0] + b[0], a[1] + b[1]],
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => return p,
            };
            let l = norm(nv);
            if l < 1e-12 {
                return p;
            }
            let nv = [nv[0] / l, nv[1] / l];
            let cos = n1.or(n2).map_or(1.0, |a| dot(nv, a)).max(0.5);
            let m = d / cos;
            [p[0] + m * nv[0], p[1] + m * nv[1]]
        })
        .collect()
}
