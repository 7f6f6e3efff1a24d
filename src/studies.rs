//! The studies of SPEC §6: a resolution ladder per method (speed against accuracy) and a
//! matrix of variants that probe where each method fails.

use crate::runner::{RunOptions, run_method};
use anyhow::{Context, Result};
use ecap_compare::convergence::{Estimate, ReferenceFile, Richardson, grid_convergence, richardson};
use ecap_compare::metrics::{MetricSettings, method_metrics};
use ecap_scene::{Case, Element, Method, RunResult, RunSummary, Status};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

/// Runs `jobs` closures at a time, each in its own rayon pool of `threads_each` threads;
/// results come back in input order.
pub fn run_parallel<T: Send>(
    tasks: Vec<Box<dyn FnOnce() -> Result<T> + Send + '_>>,
    jobs: usize,
    threads_each: usize,
) -> Vec<Result<T>> {
    let jobs = jobs.max(1);
    let n = tasks.len();
    let slots: Vec<std::sync::Mutex<Option<Result<T>>>> =
        (0..n).map(|_| std::sync::Mutex::new(None)).collect();
    let queue = std::sync::Mutex::new(tasks.into_iter().enumerate().collect::<Vec<_>>().into_iter());
    std::thread::scope(|s| {
        for _ in 0..jobs.min(n) {
            s.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads_each.max(1)).build();
                loop {
                    let next = queue.lock().expect("queue lock").next();
                    let Some((i, task)) = next else { break };
                    let out = match &pool {
                        Ok(pool) => pool.install(task),
                        Err(e) => Err(anyhow::anyhow!("thread pool: {e}")),
                    };
                    *slots[i].lock().expect("slot lock") = Some(out);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| m.into_inner().expect("slot").unwrap_or_else(|| Err(anyhow::anyhow!("not run"))))
        .collect()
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

/// One variant of the stability matrix.
#[derive(Clone, Debug, Serialize)]
pub struct Variant {
    /// Short name.
    pub name: String,
    /// The method it probes.
    pub method: Method,
    /// What is changed and why it may fail.
    pub description: String,
    /// Resolution, mm.
    pub resolution_mm: f64,
}

/// The declared matrix: each variant as (description, the modified case, resolution).
pub fn stability_matrix(case: &Case) -> Result<Vec<(Variant, Case)>> {
    let res = &case.file.resolution.coarse;
    let w = case.scene.die.width;
    let mut out = Vec::new();
    let mut add = |name: &str,
                   method: Method,
                   description: &str,
                   h: f64,
                   edit: &dyn Fn(&mut ecap_scene::CaseFile)|
     -> Result<()> {
        let mut file = case.file.clone();
        edit(&mut file);
        let text = toml::to_string(&file)?;
        let variant_case = Case::parse(&text, &format!("{} [{name}]", case.origin))
            .with_context(|| format!("stability variant {name}"))?;
        out.push((
            Variant { name: name.into(), method, description: description.into(), resolution_mm: h },
            variant_case,
        ));
        Ok(())
    };
    let dx = res.sph_spacing_mm;
    let he = res.fem_element_mm;
    add("sph-baseline", Method::Sph, "SPH as the case sets it", dx, &|_| {})?;
    add("sph-no-artificial-stress", Method::Sph, "artificial stress off: tensile instability", dx, &|f| {
        f.sph.artificial_stress = 0.0
    })?;
    add("sph-no-viscosity", Method::Sph, "artificial viscosity off: ringing, particle disorder", dx, &|f| {
        f.sph.viscosity_alpha = 0.0;
        f.sph.viscosity_beta = 0.0;
    })?;
    add("sph-cfl-x2", Method::Sph, "CFL number doubled", dx, &|f| f.sph.cfl *= 2.0)?;
    add("sph-cfl-x4", Method::Sph, "CFL number x4: beyond the explicit stability limit", dx, &|f| {
        f.sph.cfl *= 4.0
    })?;
    add("sph-spacing-w6", Method::Sph, "spacing W/6: six particles across", w / 6.0, &|_| {})?;
    add("fem-baseline", Method::Fem, "FEM as the case sets it", he, &|_| {})?;
    add("fem-plain-q4", Method::Fem, "plain Q4 without F-bar: volumetric locking", he, &|f| {
        f.fem.element = Element::Q4
    })?;
    add(
        "fem-sharp-corner-coarse",
        Method::Fem,
        "sharp outer corner (psi = 0) at a 2x coarser mesh",
        2.0 * he,
        &|f| {
            f.die.outer_angle_deg = 0.0;
            f.billet.y0_mm = None;
        },
    )?;
    add("fem-increments-x10", Method::Fem, "piston increments x10", he, &|f| f.fem.increment_ratio *= 10.0)?;
    add("fem-penalty-x0.01", Method::Fem, "contact penalty x0.01: runaway penetration", he, &|f| {
        f.fem.penalty *= 0.01
    })?;
    Ok(out)
}

/// Outcome of one stability variant.
#[derive(Clone, Debug, Serialize)]
pub struct StabilityRow {
    /// The variant.
    pub variant: Variant,
    /// Its run.
    pub run: RunSummary,
    /// Stroke reached over the stroke.
    pub stroke_fraction: f64,
    /// Tip height, mm (completed runs).
    pub tip_height_mm: Option<f64>,
    /// Relative tip-height error against the method's baseline variant.
    pub tip_error_vs_baseline: Option<f64>,
}

/// Runs the stability matrix (cached under `cache_dir`).
pub fn stability(
    case: &Case,
    cache_dir: &Path,
    jobs: usize,
    threads: usize,
    quiet: bool,
) -> Result<Vec<StabilityRow>> {
    let matrix = stability_matrix(case)?;
    let tasks: Vec<Box<dyn FnOnce() -> Result<RunResult> + Send + '_>> = matrix
        .iter()
        .map(|(v, c)| {
            let opts = RunOptions {
                resolution_mm: v.resolution_mm,
                quiet,
                fresh: false,
                cache_dir: Some(PathBuf::from(cache_dir)),
            };
            let method = v.method;
            // A solver that refuses the variant's settings is an outcome of the study too.
            Box::new(move || {
                run_method(c, method, &opts).or_else(|e| {
                    let mut r =
                        RunResult::not_implemented(method, &c.file.name, opts.resolution_mm, c.scene.stroke);
                    r.status = Status::Failed;
                    r.reason = format!("rejected before the first step: {e:#}");
                    Ok(r)
                })
            }) as Box<dyn FnOnce() -> Result<RunResult> + Send>
        })
        .collect();
    let results: Vec<RunResult> =
        run_parallel(tasks, jobs, (threads / jobs.max(1)).max(1)).into_iter().collect::<Result<_>>()?;
    let tips: Vec<Option<f64>> = matrix
        .iter()
        .zip(&results)
        .map(|((_, c), r)| if r.status == Status::Completed { headline(c, r).tip_height_mm } else { None })
        .collect();
    let baselines: Vec<(Method, Option<f64>)> = matrix
        .iter()
        .zip(&tips)
        .filter(|((v, _), _)| v.name.ends_with("baseline"))
        .map(|((v, _), t)| (v.method, *t))
        .collect();
    let baseline = |m: Method| baselines.iter().find(|(bm, _)| *bm == m).and_then(|(_, t)| *t);
    Ok(matrix
        .into_iter()
        .zip(results)
        .zip(tips)
        .map(|(((variant, _), r), tip)| {
            let base = baseline(variant.method);
            StabilityRow {
                stroke_fraction: if r.stroke_mm > 0.0 { r.stroke_reached_mm / r.stroke_mm } else { 0.0 },
                // Only variants of the same die are comparable with the baseline.
                tip_error_vs_baseline: tip
                    .zip(base)
                    .filter(|(_, b)| *b != 0.0 && !variant.name.contains("sharp-corner"))
                    .map(|(t, b)| ((t - b) / b).abs()),
                tip_height_mm: tip,
                run: r.summary(),
                variant,
            }
        })
        .collect())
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
