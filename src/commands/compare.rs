//! `ecap-bench compare` and `gate`: both methods at a named resolution (cached), the
//! comparison report, and the CI gate on it.

use super::{RunFlags, out_root, set_threads};
use crate::runner;
use anyhow::{Context, Result};
use ecap_scene::{Case, CaseError, Method, ResolutionName, Status};
use std::path::PathBuf;
use std::process::ExitCode;

/// `compare`: runs (or loads) both methods and writes the report; exit 1 when a method failed.
pub fn compare(case: &str, out: Option<PathBuf>, fresh: bool, run: &RunFlags) -> Result<ExitCode> {
    let case = ecap_scene::resolve_case(case)?;
    set_threads(run.threads)?;
    let dir = report_dir(&case, out, run.resolution);
    let summary = write(&case, run, &dir, fresh)?;
    println!("report: {}", dir.join("report.md").display());
    println!("gate: {}", summary.gate.message);
    let completed = [&summary.runs.sph, &summary.runs.fem].iter().all(|r| r.status == Status::Completed);
    Ok(if completed { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// `gate`: compare (cached), then exit 0 when the tip heights agree within the tolerance.
pub fn gate(case: &str, tolerance: Option<f64>, out: Option<PathBuf>, run: &RunFlags) -> Result<ExitCode> {
    let case = ecap_scene::resolve_case(case)?;
    if let Some(t) = tolerance
        && !(t.is_finite() && t >= 0.0)
    {
        return Err(anyhow::Error::new(CaseError::Invalid {
            path: "--tolerance".into(),
            field: "tolerance".into(),
            reason: format!("must be a finite fraction >= 0, got {t}"),
        }));
    }
    set_threads(run.threads)?;
    let dir = report_dir(&case, out, run.resolution);
    let summary = write(&case, run, &dir, false)?;
    let tol = tolerance.unwrap_or(case.file.gate.tip_height_rel_tolerance);
    match ecap_compare::gate::gate(&summary, tol, case.file.gate.front_distance_w) {
        Ok(msg) => {
            println!("{msg}");
            Ok(ExitCode::SUCCESS)
        }
        Err(msg) => {
            println!("{msg}");
            Ok(ExitCode::from(1))
        }
    }
}

/// A comparison's folder: `out/<case>/<resolution>` unless given.
pub fn report_dir(case: &Case, out: Option<PathBuf>, resolution: ResolutionName) -> PathBuf {
    let word = crate::studies::reproduce::resolution_word(resolution);
    out.unwrap_or_else(|| out_root().join(&case.file.name).join(word))
}

/// Runs (or loads) both methods at the named resolution and writes the report.
pub fn write(
    case: &Case,
    run: &RunFlags,
    dir: &std::path::Path,
    fresh: bool,
) -> Result<ecap_compare::summary::ComparisonSummary> {
    let res = case.resolution(run.resolution);
    let cache_dir = Some(crate::cache::default_dir());
    let mut results = Vec::new();
    for (method, h) in [(Method::Sph, res.sph_spacing_mm), (Method::Fem, res.fem_element_mm)] {
        let opts =
            runner::RunOptions { resolution_mm: h, quiet: run.quiet, fresh, cache_dir: cache_dir.clone() };
        let r = runner::run_method(case, method, &opts)?;
        if !run.quiet || r.status != Status::Completed {
            eprintln!(
                "{method}: {} at {:.2}/{:.1} mm in {:.1} s{}",
                r.status.name(),
                r.stroke_reached_mm,
                r.stroke_mm,
                r.cost.wall_s,
                if r.reason.is_empty() { String::new() } else { format!(" ({})", r.reason) }
            );
        }
        results.push(r);
    }
    let summary = ecap_compare::report::write_report(
        case,
        &results[0],
        &results[1],
        dir,
        crate::studies::sweep::find_reference(case).as_ref(),
    )
    .with_context(|| format!("writing the report in {}", dir.display()))?;
    Ok(summary)
}
