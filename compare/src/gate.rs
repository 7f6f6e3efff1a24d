//! The CI gate on the SPH–FEM tip-height difference, optionally also on the front-shape
//! distance (SPEC §5.1).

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

/// The front-shape distance of a summary: `(mean mm, mean / W, max mm)`.
pub fn front_distance(summary: &ComparisonSummary) -> Option<(f64, f64, f64)> {
    let e = summary.metrics.get("front_distance_mm")?;
    let get = |k: &str| e.extra.get(k).and_then(|v| v.as_f64());
    Some((get("mean_mm")?, get("mean_w")?, get("max_mm")?))
}

/// A fraction as a percentage with up to four decimals (0.0001 prints 0.01, not 0.0).
fn percent(x: f64) -> String {
    format!("{:.4}", 100.0 * x).trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The gate (SPEC §5.1): passes iff both runs completed, `|tip_SPH - tip_FEM| / tip_FEM <=
/// tolerance` and, when `front_distance_w` is given, the mean front-shape distance over W is
/// at most it. The message always gives the front-shape distance. `Ok` with a one-line
/// message on pass, `Err` with a one-line reason on fail.
pub fn gate(
    summary: &ComparisonSummary,
    tolerance: f64,
    front_distance_w: Option<f64>,
) -> Result<String, String> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(format!("invalid tolerance {tolerance}: must be a finite fraction >= 0"));
    }
    if let Some(t) = front_distance_w
        && !(t.is_finite() && t >= 0.0)
    {
        return Err(format!("invalid front-distance tolerance {t}: must be a finite fraction of W >= 0"));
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
        return Err(format!("gate fails: no {missing} tip height (front not in the exit channel?)"));
    };
    if f.is_nan() || f <= 0.0 {
        return Err(format!("gate fails: FEM tip height {f:.3} mm is not positive"));
    }
    let rel = (s - f).abs() / f;
    let tip_ok = rel <= tolerance;
    let mut line = format!(
        "tip height SPH {s:.3} mm, FEM {f:.3} mm: |SPH-FEM|/FEM = {:.1} % {} tolerance {} %",
        100.0 * rel,
        if tip_ok { "<=" } else { ">" },
        percent(tolerance)
    );
    let front = front_distance(summary);
    let front_ok = match (front, front_distance_w) {
        (Some((mean, mean_w, max)), t) => {
            line.push_str(&format!(
                "; front distance mean {mean:.3} mm = {:.2} % W, max {max:.3} mm",
                100.0 * mean_w
            ));
            match t {
                Some(t) => {
                    let ok = mean_w <= t;
                    line.push_str(&format!(
                        " ({} tolerance {} % W)",
                        if ok { "<=" } else { ">" },
                        percent(t)
                    ));
                    ok
                }
                None => {
                    line.push_str(" (not gated)");
                    true
                }
            }
        }
        (None, Some(_)) => {
            line.push_str("; no front distance (the runs did not end at the same stroke)");
            false
        }
        (None, None) => true,
    };
    if tip_ok && front_ok { Ok(format!("gate passes: {line}")) } else { Err(format!("gate fails: {line}")) }
}
