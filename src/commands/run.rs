//! `ecap-bench run` (one method on one case, its outputs in a folder) and `run-plan` (one
//! line of a study's plan into the cache: an array task).

use super::{RunFlags, out_root, set_threads};
use crate::runner;
use anyhow::Result;
use ecap_scene::{CaseError, Method, Status};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `run`: `method` on `case` at the named resolution or `resolution_mm`, never cached; exit 1
/// when the run did not complete.
pub fn run(
    case: &str,
    method: Method,
    resolution_mm: Option<f64>,
    out: Option<PathBuf>,
    run: &RunFlags,
) -> Result<ExitCode> {
    let case = ecap_scene::resolve_case(case)?;
    set_threads(run.threads)?;
    let res = case.resolution(run.resolution);
    let resolution_mm = resolution_mm.unwrap_or(match method {
        Method::Sph => res.sph_spacing_mm,
        Method::Fem => res.fem_element_mm,
    });
    if !(resolution_mm > 0.0 && resolution_mm <= case.scene.billet_width / 4.0) {
        return Err(anyhow::Error::new(CaseError::Invalid {
            path: "--resolution-mm".into(),
            field: "resolution_mm".into(),
            reason: format!("must be in (0, W/4 = {} mm]", case.scene.billet_width / 4.0),
        }));
    }
    let opts = runner::RunOptions { resolution_mm, quiet: run.quiet, fresh: true, cache_dir: None };
    let result = runner::run_method(&case, method, &opts)?;
    let dir = out.unwrap_or_else(|| out_root().join(&case.file.name).join("runs").join(method.name()));
    runner::write_run_outputs(&result, &dir)?;
    let s = result.summary();
    println!(
        "{method} {}: {} at {:.2}/{:.1} mm, {} steps, {:.1} s -> {}",
        case.file.name,
        s.status.name(),
        s.stroke_reached_mm,
        s.stroke_mm,
        s.steps,
        s.wall_s,
        dir.join("summary.json").display()
    );
    match s.status {
        Status::Completed => Ok(ExitCode::SUCCESS),
        Status::Failed | Status::NotImplemented => {
            eprintln!("{method} run {}: {}", s.status.name(), s.reason);
            Ok(ExitCode::from(1))
        }
    }
}

/// `run-plan`: line `index` of `plan` into the cache ($ECAP_BENCH_CACHE).
pub fn run_plan(plan: &Path, index: usize, threads: Option<usize>, quiet: bool) -> Result<ExitCode> {
    let lines = crate::studies::plan::read_plan(plan)?;
    let Some(line) = lines.get(index) else {
        return Err(anyhow::Error::new(CaseError::Invalid {
            path: plan.display().to_string(),
            field: "--index".into(),
            reason: format!(
                "the plan has {} lines (0 to {}), got {index}",
                lines.len(),
                lines.len().saturating_sub(1)
            ),
        }));
    };
    set_threads(threads)?;
    let r = crate::studies::plan::run_line(line, &crate::cache::default_dir(), quiet)?;
    println!(
        "{}: {} at {:.2}/{:.1} mm in {:.1} s{}",
        line.describe(),
        r.status.name(),
        r.stroke_reached_mm,
        r.stroke_mm,
        r.cost.wall_s,
        if r.reason.is_empty() { String::new() } else { format!(" ({})", r.reason) }
    );
    Ok(ExitCode::SUCCESS)
}
