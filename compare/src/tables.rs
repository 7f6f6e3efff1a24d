//! CSV tables of the report: metrics, force histories, leading faces, tip height vs stroke.

use crate::error::CompareError;
use crate::metrics::MethodMetrics;
use crate::summary::{ComparisonSummary, METRICS};
use ecap_scene::RunResult;
use std::path::Path;

fn csv_bytes<F>(path: &Path, header: &[&str], fill: F) -> Result<(), CompareError>
where
    F: FnOnce(&mut csv::Writer<Vec<u8>>) -> csv::Result<()>,
{
    let err = |e: csv::Error| CompareError::Csv { path: path.display().to_string(), message: e.to_string() };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(err)?;
    fill(&mut w).map_err(err)?;
    let bytes = w
        .into_inner()
        .map_err(|e| CompareError::Csv { path: path.display().to_string(), message: e.to_string() })?;
    crate::atomic::write(path, &bytes)
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// `metrics.csv`: one row per metric: name, unit, sph, fem, rel_diff, paper and tolerance
/// per method, analytic, pass per method (empty where null).
pub fn write_metrics(path: &Path, s: &ComparisonSummary) -> Result<(), CompareError> {
    let header = [
        "metric",
        "unit",
        "sph",
        "fem",
        "rel_diff",
        "paper_sph",
        "paper_fem",
        "tolerance_sph",
        "tolerance_fem",
        "analytic",
        "pass_sph",
        "pass_fem",
    ];
    csv_bytes(path, &header, |w| {
        for (name, ..) in METRICS {
            let Some(e) = s.metrics.get(*name) else { continue };
            let pb = |v: Option<bool>| v.map_or(String::new(), |b| b.to_string());
            w.write_record([
                name.to_string(),
                e.unit.clone(),
                opt(e.sph),
                opt(e.fem),
                opt(e.rel_diff),
                opt(e.paper.and_then(|p| p.sph)),
                opt(e.paper.and_then(|p| p.fem)),
                opt(e.tolerance.and_then(|p| p.sph)),
                opt(e.tolerance.and_then(|p| p.fem)),
                opt(e.analytic),
                pb(e.pass.and_then(|p| p.sph)),
                pb(e.pass.and_then(|p| p.fem)),
            ])?;
        }
        Ok(())
    })
}

/// `force_history.csv`: method, stroke, force and energies of both runs.
pub fn write_force(path: &Path, runs: &[&RunResult]) -> Result<(), CompareError> {
    let header = [
        "method",
        "stroke_mm",
        "force_n_per_mm",
        "kinetic_nmm_per_mm",
        "plastic_work_nmm_per_mm",
        "external_work_nmm_per_mm",
    ];
    csv_bytes(path, &header, |w| {
        for r in runs {
            for h in &r.history {
                w.write_record([
                    r.method.name().to_string(),
                    h.stroke_mm.to_string(),
                    h.force_n_per_mm.to_string(),
                    h.kinetic.to_string(),
                    h.plastic_work.to_string(),
                    h.external_work.to_string(),
                ])?;
            }
        }
        Ok(())
    })
}

/// `leading_face.csv`: method, point order along the face (outer to inner), x, y in the
/// final frame.
pub fn write_leading_faces(path: &Path, ms: &[&MethodMetrics]) -> Result<(), CompareError> {
    write_polylines(path, ms, |m| &m.leading_face)
}

/// One row per point of each method's polyline `line(m)`: method, index, x, y.
fn write_polylines(
    path: &Path,
    ms: &[&MethodMetrics],
    line: impl Fn(&MethodMetrics) -> &[ecap_scene::Vec2],
) -> Result<(), CompareError> {
    csv_bytes(path, &["method", "index", "x_mm", "y_mm"], |w| {
        for m in ms {
            for (i, p) in line(m).iter().enumerate() {
                w.write_record([
                    m.method.name().to_string(),
                    i.to_string(),
                    p[0].to_string(),
                    p[1].to_string(),
                ])?;
            }
        }
        Ok(())
    })
}

/// `surface.csv`: method, point order along the material's surface (a closed
/// counter-clockwise loop), x, y in the final frame.
pub fn write_surfaces(path: &Path, ms: &[&MethodMetrics]) -> Result<(), CompareError> {
    write_polylines(path, ms, |m| &m.surface)
}

/// `tip_height_vs_stroke.csv`: method, stroke, tip height, foremost point (empty before
/// the face reaches the exit channel).
pub fn write_tip_vs_stroke(path: &Path, ms: &[&MethodMetrics]) -> Result<(), CompareError> {
    csv_bytes(path, &["method", "stroke_mm", "tip_height_mm", "foremost_mm"], |w| {
        for m in ms {
            for t in &m.tip_vs_stroke {
                w.write_record([
                    m.method.name().to_string(),
                    t.stroke_mm.to_string(),
                    opt(t.tip_height_mm),
                    opt(t.foremost_mm),
                ])?;
            }
        }
        Ok(())
    })
}
