//! Observed order of convergence and Richardson extrapolation from a resolution ladder.

/// `f(h) = f* + C h^p` fitted through the three finest rungs: the observed order `p`, the
/// extrapolated value `f*` and `C`. `None` when the three are not monotone (no asymptotic
/// range) or degenerate.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Richardson {
    /// Observed order p.
    pub order: f64,
    /// Extrapolated value f* at h -> 0.
    pub extrapolated: f64,
}

/// Fits `f = f* + C h^p` through three `(h, f)` pairs (any order, distinct h).
pub fn richardson(points: &[(f64, f64)]) -> Option<Richardson> {
    let mut pts: Vec<(f64, f64)> =
        points.iter().copied().filter(|(h, f)| h.is_finite() && f.is_finite()).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if pts.len() < 3 {
        return None;
    }
    let [(h1, f1), (h2, f2), (h3, f3)] = [pts[0], pts[1], pts[2]];
    let (d21, d32) = (f2 - f1, f3 - f2);
    if d21 == 0.0 || d32 == 0.0 || d21.signum() != d32.signum() || h1 <= 0.0 || h1 == h2 || h2 == h3 {
        return None;
    }
    let target = d32 / d21;
    // g(p) = (h3^p - h2^p)/(h2^p - h1^p) increases monotonically in p; solve g(p) = target.
    let g = |p: f64| (h3.powf(p) - h2.powf(p)) / (h2.powf(p) - h1.powf(p));
    // Orders outside (0.05, 8) mean the rungs are not in the asymptotic range.
    let (mut lo, mut hi) = (0.05, 8.0);
    if !(g(lo) <= target && target <= g(hi)) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < target { lo = mid } else { hi = mid }
    }
    let p = 0.5 * (lo + hi);
    let c = d21 / (h2.powf(p) - h1.powf(p));
    Some(Richardson { order: p, extrapolated: f1 - c * h1.powf(p) })
}
