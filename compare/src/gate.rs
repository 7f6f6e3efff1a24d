//! The CI gate on the SPH–FEM tip-height difference (SPEC §5.1).

use crate::summary::ComparisonSummary;
use ecap_scene::{RunSummary, Status};

fn status_line(run: &RunSummary) -> String {
    let status = run.status.describe();
    let reason = if run.reason.is_empty() { String::new() } else { format!(": {}", run.reason) };
    format!(
        "{} {status}{reason} (stroke {:.2} of {:.2} mm)",
        run.method.name().to_uppercase(),
        run.stroke_reached_mm,
        run.stroke_mm
    )
}

/// The gate: passes iff both runs completed and `|tip_SPH - tip_FEM| / tip_FEM <= tolerance`.
/// `Ok` with a one-line message on pass, `Err` with a one-line reason on fail.
pub fn gate(summary: &ComparisonSummary, tolerance: f64) -> Result<String, String> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(format!("invalid tolerance {tolerance}: must be a finite fraction >= 0"));
    }
    for run in [&summary.runs.sph, &summary.runs.fem] {
        if run.status != Status::Completed {
            return Err(format!("gate fails: {}", status_line(run)));
        }
    }
    let tip = summary.metrics.get("tip_height_mm");
    let (s, f) = (tip.and_then(|t| t.sph), tip.and_then(|t| t.fem));
    let (Some(s), Some(f)) = (s, f) else {
        let missing = match (s, f) {
            (None, None) => "SPH and FEM",
            (None, _) => "SPH",
            _ => "FEM",
        };
        return Err(format!("gate fails: no {missing} tip height (leading face not in the exit channel?)"));
    };
    if f.is_nan() || f <= 0.0 {
        return Err(format!("gate fails: FEM tip height {f:.3} mm is not positive"));
    }
    let rel = (s - f).abs() / f;
    let line = format!(
        "tip height SPH {s:.3} mm, FEM {f:.3} mm: |SPH-FEM|/FEM = {:.1} % {} tolerance {} %",
        100.0 * rel,
        if rel <= tolerance { "<=" } else { ">" },
        // The tolerance as given (0.0001 prints 0.01, not 0.0).
        format!("{:.4}", 100.0 * tolerance).trim_end_matches('0').trim_end_matches('.')
    );
    if rel <= tolerance { Ok(format!("gate passes: {line}")) } else { Err(format!("gate fails: {line}")) }
}
