//! Observed order of convergence, Richardson extrapolation and Roache's grid convergence
//! index from a resolution ladder: the converged reference value with its uncertainty.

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

/// Roache's safety factor with three or more rungs (an observed order).
pub const SAFETY_THREE_GRIDS: f64 = 1.25;
/// Roache's safety factor when no order can be observed (two rungs, or oscillating).
pub const SAFETY_NO_ORDER: f64 = 3.0;
/// Observed orders outside this range mean the rungs are not in the asymptotic range: the
/// schemes are first to second order, contact and plasticity can lower it, not below 0.5.
pub const ASYMPTOTIC_ORDERS: (f64, f64) = (0.5, 3.0);

/// A converged estimate of one metric from a ladder: Roache's grid convergence index (GCI,
/// Roache 1994, *J Fluids Eng* 116; Celik et al. 2008, *J Fluids Eng* 130, 078001).
///
/// With the three finest rungs `h1 < h2 < h3` and the observed order `p` ([`richardson`]),
/// `GCI_fine = Fs |(f2 - f1)/f1| / (r21^p - 1)`, `r21 = h2/h1`, `Fs = 1.25`: the relative
/// band around the finest value `f1` that holds the converged value. Without an order
/// (two rungs, or oscillating ones) `GCI_fine = 3 max|f_i - f1| / |f1|`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Finest rung, mm.
    pub finest_h_mm: f64,
    /// Value at the finest rung.
    pub finest: f64,
    /// Observed order p (three monotone rungs only).
    pub order: Option<f64>,
    /// Richardson-extrapolated value (three monotone rungs only).
    pub extrapolated: Option<f64>,
    /// Relative uncertainty of the finest value (Roache's GCI_fine).
    pub gci_fine: f64,
    /// `GCI_32 / (r21^p GCI_21)`: ≈ 1 in the asymptotic range (Roache's check).
    pub asymptotic_ratio: Option<f64>,
    /// Whether the rungs are in the asymptotic range (monotone, order in [`ASYMPTOTIC_ORDERS`]).
    pub asymptotic: bool,
    /// The reference value: the extrapolated one in the asymptotic range, else the finest.
    pub value: f64,
    /// `value` lies in `[band[0], band[1]] = f1 (1 ± GCI_fine)`.
    pub band: [f64; 2],
    /// The rungs used, finest first, `(h, f)`.
    pub rungs: Vec<(f64, f64)>,
}

impl Estimate {
    /// Relative error of `v` against the reference value.
    pub fn error(&self, v: f64) -> f64 {
        ((v - self.value) / self.value).abs()
    }

    /// One line for tables: the value, its band and the asymptotic flag.
    pub fn describe(&self, digits: usize) -> String {
        let order = self.order.map_or("no order".to_string(), |p| format!("p = {p:.2}"));
        format!(
            "{:.digits$} ± {:.1} % ({order}{})",
            self.value,
            100.0 * self.gci_fine,
            if self.asymptotic { "" } else { ", not asymptotic" }
        )
    }
}

/// [`Estimate`] from the rungs `(h, f)` of one method (at least two finite ones).
pub fn grid_convergence(points: &[(f64, f64)]) -> Option<Estimate> {
    let mut pts: Vec<(f64, f64)> =
        points.iter().copied().filter(|(h, f)| *h > 0.0 && h.is_finite() && f.is_finite()).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.truncate(3);
    if pts.len() < 2 || pts[0].1 == 0.0 {
        return None;
    }
    let (h1, f1) = pts[0];
    let fit = if pts.len() == 3 { richardson(&pts) } else { None };
    let (gci, ratio, asymptotic, extrapolated, order) = match fit {
        Some(Richardson { order: p, extrapolated }) => {
            let (h2, f2) = pts[1];
            let (h3, f3) = pts[2];
            let (r21, r32) = (h2 / h1, h3 / h2);
            let gci21 = SAFETY_THREE_GRIDS * ((f2 - f1) / f1).abs() / (r21.powf(p) - 1.0);
            let gci32 = SAFETY_THREE_GRIDS * ((f3 - f2) / f2).abs() / (r32.powf(p) - 1.0);
            let ratio = gci32 / (r21.powf(p) * gci21);
            let asym = (ASYMPTOTIC_ORDERS.0..=ASYMPTOTIC_ORDERS.1).contains(&p);
            (gci21, Some(ratio), asym, Some(extrapolated), Some(p))
        }
        None => {
            let spread = pts[1..].iter().map(|(_, f)| (f - f1).abs()).fold(0.0, f64::max);
            (SAFETY_NO_ORDER * spread / f1.abs(), None, false, None, None)
        }
    };
    let value = if asymptotic { extrapolated.unwrap_or(f1) } else { f1 };
    let half = gci * f1.abs();
    Some(Estimate {
        finest_h_mm: h1,
        finest: f1,
        order,
        extrapolated,
        gci_fine: gci,
        asymptotic_ratio: ratio,
        asymptotic,
        value,
        band: [f1 - half, f1 + half],
        rungs: pts,
    })
}

/// `reference.json` of a sweep: each metric's converged estimate for each method.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ReferenceFile {
    /// The case name.
    pub case: String,
    /// `method -> metric -> estimate` (methods `sph`, `fem`; metric keys as in summary.json).
    pub estimates: std::collections::BTreeMap<String, std::collections::BTreeMap<String, Estimate>>,
}

impl ReferenceFile {
    /// The estimate of `metric` for `method`.
    pub fn get(&self, method: &str, metric: &str) -> Option<&Estimate> {
        self.estimates.get(method)?.get(metric)
    }

    /// Reads a `reference.json`.
    pub fn read(path: &std::path::Path) -> Result<Self, crate::CompareError> {
        let fail =
            |message: String| crate::CompareError::Reference { path: path.display().to_string(), message };
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        serde_json::from_str(&text).map_err(|e| fail(e.to_string()))
    }
}

/// A sweep's reference file and where it was read from.
#[derive(Clone, Debug)]
pub struct ReferenceSource {
    /// The file, as given or found.
    pub path: String,
    /// Its contents.
    pub file: ReferenceFile,
}

/// One metric of a comparison against the converged FEM value.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceRow {
    /// The converged FEM value.
    pub value: f64,
    /// Its relative uncertainty (GCI_fine).
    pub gci_fine: f64,
    /// Its band.
    pub band: [f64; 2],
    /// Whether the FEM ladder was in the asymptotic range.
    pub asymptotic: bool,
    /// Finest FEM rung of the sweep, mm.
    pub finest_h_mm: f64,
    /// This comparison's SPH and FEM values.
    pub sph: Option<f64>,
    /// See `sph`.
    pub fem: Option<f64>,
    /// Relative errors against `value`.
    pub sph_error: Option<f64>,
    /// See `sph_error`.
    pub fem_error: Option<f64>,
}

/// Each method's error against a sweep's converged FEM values (in `summary.json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceCheck {
    /// The `reference.json` read.
    pub source: String,
    /// Per metric key.
    pub metrics: std::collections::BTreeMap<String, ReferenceRow>,
}

impl ReferenceSource {
    /// The FEM estimates against the values `(sph, fem)` of each metric `key`.
    pub fn check(&self, values: impl Fn(&str) -> (Option<f64>, Option<f64>)) -> ReferenceCheck {
        let mut metrics = std::collections::BTreeMap::new();
        for (key, e) in self.file.estimates.get("fem").into_iter().flatten() {
            let (sph, fem) = values(key);
            metrics.insert(
                key.clone(),
                ReferenceRow {
                    value: e.value,
                    gci_fine: e.gci_fine,
                    band: e.band,
                    asymptotic: e.asymptotic,
                    finest_h_mm: e.finest_h_mm,
                    sph,
                    fem,
                    sph_error: sph.map(|v| e.error(v)),
                    fem_error: fem.map(|v| e.error(v)),
                },
            );
        }
        ReferenceCheck { source: self.path.clone(), metrics }
    }
}
