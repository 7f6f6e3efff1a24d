//! The stability matrix of SPEC §6: declared variants of each method (settings off, CFL up,
//! coarse meshes, weak penalty) run to completion or failure, to show where each one breaks.

pub mod figures;
pub mod report;

use crate::runner::{RunOptions, run_method};
use crate::studies::run_parallel;
use crate::studies::sweep::headline;
use anyhow::{Context, Result};
use ecap_scene::{Case, Element, Method, RunResult, RunSummary, Status};
use serde::Serialize;
use std::path::{Path, PathBuf};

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
            // A solver that refuses the variant's settings is an outcome of the study too (a
            // run stopped by a signal is not: it resumes when the study runs again).
            Box::new(move || {
                run_method(c, method, &opts).or_else(|e| {
                    if e.is::<crate::checkpoint::Stopped>() {
                        return Err(e);
                    }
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
