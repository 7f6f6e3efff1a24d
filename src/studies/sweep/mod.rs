//! The resolution sweep of SPEC §6: each method at each rung of its ladder (speed against
//! accuracy), the errors against the finest run and the references, observed orders and
//! the converged estimates written as `reference.json`.

pub mod figures;
pub mod report;

use crate::runner::{RunOptions, run_method};
use crate::studies::run_parallel;
use anyhow::Result;
use ecap_compare::convergence::{Estimate, ReferenceFile, Richardson, grid_convergence, richardson};
use ecap_compare::metrics::{MetricSettings, method_metrics};
use ecap_scene::{Case, Method, RunResult, RunSummary, Status};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The headline metrics of one run that the studies chart.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Headline {
    /// Tip height, mm.
    pub tip_height_mm: Option<f64>,
    /// ABCD band mean PEEQ.
    pub abcd_strain: Option<f64>,
    /// Mean piston force over the second half of the stroke, N/mm.
    pub mean_force_n_per_mm: Option<f64>,
    /// Relative L2 difference of the final PEEQ field from the finest run of the same
    /// method (0 for the finest itself).
    pub field_l2_vs_finest: Option<f64>,
}

impl Headline {
    /// The metric by key.
    pub fn get(&self, key: &str) -> Option<f64> {
        match key {
            "tip_height_mm" => self.tip_height_mm,
            "abcd_strain" => self.abcd_strain,
            "mean_force_n_per_mm" => self.mean_force_n_per_mm,
            "field_l2_vs_finest" => self.field_l2_vs_finest,
            _ => None,
        }
    }
}

/// Keys of the charted metrics, their labels and units.
pub const HEADLINE_METRICS: &[(&str, &str)] = &[
    ("tip_height_mm", "tip height (mm)"),
    ("abcd_strain", "ABCD mean PEEQ"),
    ("mean_force_n_per_mm", "mean piston force (N/mm)"),
    ("field_l2_vs_finest", "PEEQ field L2 difference"),
];

/// Headline metrics of a run (the field difference is filled in by the sweep).
pub fn headline(case: &Case, result: &RunResult) -> Headline {
    let m = method_metrics(&MetricSettings::from_case(case), result);
    Headline {
        tip_height_mm: m.tip.as_ref().map(|t| t.height_mm),
        abcd_strain: m.abcd.as_ref().map(|a| a.mean),
        mean_force_n_per_mm: m.mean_force_n_per_mm,
        field_l2_vs_finest: None,
    }
}

/// One rung of a ladder: its run summary and metrics.
#[derive(Clone, Debug, Serialize)]
pub struct Rung {
    /// The method.
    pub method: Method,
    /// Spacing or element size, mm.
    pub resolution_mm: f64,
    /// The run.
    pub run: RunSummary,
    /// Its metrics.
    pub metrics: Headline,
    /// Error of each metric against the method's finest completed run.
    pub error_vs_finest: BTreeMap<String, f64>,
    /// Error of each metric against the analytical or paper value, where one exists.
    pub error_vs_reference: BTreeMap<String, f64>,
}

/// Observed order of one metric for one method.
#[derive(Clone, Debug, Serialize)]
pub struct Order {
    /// The method.
    pub method: Method,
    /// The metric key.
    pub metric: String,
    /// The fit through the three finest rungs, when they are monotone.
    pub fit: Option<Richardson>,
}

/// The sweep's result.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// Case name.
    pub case: String,
    /// Every run.
    pub rungs: Vec<Rung>,
    /// Observed orders.
    pub orders: Vec<Order>,
    /// Reference value of each metric (analytical or paper), with its source.
    pub references: BTreeMap<String, (f64, String)>,
    /// Each method's converged estimate of each metric (GCI), written as `reference.json`.
    pub estimates: ReferenceFile,
}

/// Metrics whose converged value the sweep estimates (the field difference has none).
pub const ESTIMATED_METRICS: &[&str] = &["tip_height_mm", "abcd_strain", "mean_force_n_per_mm"];

impl Sweep {
    /// The converged FEM estimate of `metric`, the reference both methods are measured against.
    pub fn fem_reference(&self, metric: &str) -> Option<&Estimate> {
        self.estimates.get("fem", metric)
    }
}

/// Reference values per metric: the case's paper values (method `any`, or the method's)
/// and the analytical ABCD strain (Iwahashi) and slip-line force (psi = 0, H = 0).
pub fn references(case: &Case, method: Method) -> BTreeMap<String, (f64, String)> {
    let mut out = BTreeMap::new();
    for r in &case.file.references {
        if r.method == "any" || r.method == method.name() {
            out.insert(r.metric.clone(), (r.value, r.source.clone()));
        }
    }
    let s = &case.scene;
    out.entry("abcd_strain".into()).or_insert((
        ecap_scene::iwahashi1996::iwahashi_strain(s.die.phi, s.die.psi),
        "Iwahashi et al. 1996".into(),
    ));
    // Energy balance of a rigid-plastic billet: F = W (sigma_y0 eps + H eps^2 / 2) with
    // Iwahashi's eps (for psi = 0, H = 0 the slip-line 2k W).
    let eps = ecap_scene::iwahashi1996::iwahashi_strain(s.die.phi, s.die.psi);
    let m = &s.material;
    out.entry("mean_force_n_per_mm".into()).or_insert((
        s.die.width * (m.yield_stress * eps + 0.5 * m.hardening_modulus * eps * eps),
        "energy balance with Iwahashi strain".into(),
    ));
    out
}

/// The sweep: every (method, resolution) of the ladders, cached under `cache_dir`, so an
/// interrupted sweep resumes from the runs already finished.
pub fn sweep(
    case: &Case,
    ladders: &[(Method, Vec<f64>)],
    cache_dir: &Path,
    jobs: usize,
    threads: usize,
    quiet: bool,
) -> Result<(Sweep, Vec<RunResult>)> {
    let mut plan = Vec::new();
    for (method, ladder) in ladders {
        for &h in ladder {
            plan.push((*method, h));
        }
    }
    let tasks: Vec<Box<dyn FnOnce() -> Result<RunResult> + Send + '_>> = plan
        .iter()
        .map(|&(method, h)| {
            let opts = RunOptions {
                resolution_mm: h,
                quiet,
                fresh: false,
                cache_dir: Some(cache_dir.to_path_buf()),
            };
            Box::new(move || run_method(case, method, &opts)) as Box<dyn FnOnce() -> Result<RunResult> + Send>
        })
        .collect();
    let threads_each = (threads / jobs.max(1)).max(1);
    let results: Vec<RunResult> =
        run_parallel(tasks, jobs, threads_each).into_iter().collect::<Result<_>>()?;

    let mut rungs = Vec::new();
    let mut orders = Vec::new();
    let mut all_refs = BTreeMap::new();
    let mut estimates = ReferenceFile { case: case.file.name.clone(), ..Default::default() };
    for (method, _) in ladders {
        let idx: Vec<usize> = (0..plan.len()).filter(|&i| plan[i].0 == *method).collect();
        let finest = idx
            .iter()
            .copied()
            .filter(|&i| results[i].status == Status::Completed)
            .min_by(|&a, &b| plan[a].1.total_cmp(&plan[b].1));
        let mut heads: Vec<Headline> = idx.iter().map(|&i| headline(case, &results[i])).collect();
        if let Some(f) = finest {
            let fs = field_sampler(&results[f]);
            for (k, &i) in idx.iter().enumerate() {
                heads[k].field_l2_vs_finest = match (&fs, field_sampler(&results[i])) {
                    (Some(b), Some(a)) if results[i].status == Status::Completed => {
                        let dx = plan[f].1.max(plan[i].1);
                        ecap_compare::field::field_difference(&a, b, dx, 200_000).map(|d| d.l2_rel)
                    }
                    _ => None,
                };
            }
        }
        let refs = references(case, *method);
        let finest_head = finest.and_then(|f| idx.iter().position(|&i| i == f)).map(|k| heads[k].clone());
        for (k, &i) in idx.iter().enumerate() {
            let mut err_f = BTreeMap::new();
            let mut err_r = BTreeMap::new();
            for (key, _) in HEADLINE_METRICS {
                let v = heads[k].get(key);
                if *key == "field_l2_vs_finest" {
                    if let Some(v) = v {
                        err_f.insert(key.to_string(), v);
                    }
                    continue;
                }
                if let (Some(v), Some(fv)) = (v, finest_head.as_ref().and_then(|h| h.get(key)))
                    && fv != 0.0
                {
                    err_f.insert(key.to_string(), ((v - fv) / fv).abs());
                }
                if let (Some(v), Some((r, _))) = (v, refs.get(*key))
                    && *r != 0.0
                {
                    err_r.insert(key.to_string(), ((v - r) / r).abs());
                }
            }
            rungs.push(Rung {
                method: *method,
                resolution_mm: plan[i].1,
                run: results[i].summary(),
                metrics: heads[k].clone(),
                error_vs_finest: err_f,
                error_vs_reference: err_r,
            });
        }
        // `(h, value)` of `key` over the completed rungs of this method.
        let rungs_of = |key: &str| -> Vec<(f64, f64)> {
            idx.iter()
                .zip(&heads)
                .filter(|(i, _)| results[**i].status == Status::Completed)
                .filter_map(|(i, h)| Some((plan[*i].1, h.get(key)?)))
                .collect()
        };
        for (key, _) in HEADLINE_METRICS.iter().filter(|(k, _)| *k != "field_l2_vs_finest") {
            orders.push(Order { method: *method, metric: key.to_string(), fit: richardson(&rungs_of(key)) });
        }
        for key in ESTIMATED_METRICS {
            if let Some(e) = grid_convergence(&rungs_of(key)) {
                estimates.estimates.entry(method.name().to_string()).or_default().insert(key.to_string(), e);
            }
        }
        for (k, v) in refs {
            all_refs.insert(format!("{}:{k}", method.name()), v);
        }
    }
    // Where the FEM has converged estimates, both methods are measured against them: the
    // analytical values are bounds or estimates, not values to converge to.
    for r in &mut rungs {
        for key in ESTIMATED_METRICS {
            if let (Some(e), Some(v)) = (estimates.get("fem", key), r.metrics.get(key)) {
                r.error_vs_reference.insert(key.to_string(), e.error(v));
            }
        }
    }
    Ok((Sweep { case: case.file.name.clone(), rungs, orders, references: all_refs, estimates }, results))
}

fn field_sampler(r: &RunResult) -> Option<ecap_compare::field::FieldSampler> {
    let frame = r.final_frame()?;
    ecap_compare::field::FieldSampler::eps_p(r, frame)
}

/// The case's converged reference: `out/<case>/sweep/reference.json` (the user's newest sweep)
/// or else the committed `reports/<case>/sweep/reference.json`; one for another case is ignored.
pub fn find_reference(case: &Case) -> Option<ecap_compare::convergence::ReferenceSource> {
    ["out", "reports"].iter().find_map(|root| {
        let path = Path::new(root).join(&case.file.name).join("sweep").join("reference.json");
        let file = ReferenceFile::read(&path).ok().filter(|f| f.case == case.file.name)?;
        Some(ecap_compare::convergence::ReferenceSource { path: path.display().to_string(), file })
    })
}
