//! The `compare` and `gate` subcommands' calls into `ecap-compare`: the interface the
//! runner uses once it has run (or loaded from cache) the SPH and FEM results.

use anyhow::Context;
use ecap_compare::ComparisonSummary;
use ecap_scene::{Case, RunResult};
use std::path::Path;

/// Computes every SPEC §5 metric of `sph` and `fem` on `case` and writes the report folder
/// `out_dir` (`report.md`, figures as PNG and SVG, `summary.json`, CSV tables, VTU of each
/// final state; every file atomically). Returns the summary written as `summary.json`.
pub fn compare(
    case: &Case,
    sph: &RunResult,
    fem: &RunResult,
    out_dir: &Path,
) -> anyhow::Result<ComparisonSummary> {
    ecap_compare::write_report(case, sph, fem, out_dir)
        .with_context(|| format!("writing the comparison report in {}", out_dir.display()))
}

/// The CI gate on a summary: `Ok(message)` when both methods completed and
/// `|tip_SPH - tip_FEM| / tip_FEM <= tolerance`, else `Err(one-line reason)`.
pub fn gate(summary: &ComparisonSummary, tolerance: f64) -> Result<String, String> {
    ecap_compare::gate(summary, tolerance)
}
