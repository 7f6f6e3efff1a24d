//! Writing the stability table (markdown, CSV), JSON and chart (`reports/<case>/stability/`).

use super::StabilityRow;
use super::figures::{StabilityBar, StabilityFigure};
use crate::studies::opt;
use anyhow::Result;
use ecap_compare::figures::render;
use ecap_scene::Status;
use ecap_scene::io::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// Writes the stability table (markdown and CSV), JSON and chart.
pub fn write_stability(case: &str, rows: &[StabilityRow], dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join("stability.json"), &serde_json::to_vec_pretty(rows)?)?;
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record([
        "variant",
        "method",
        "resolution_mm",
        "status",
        "reason",
        "stroke_fraction",
        "steps",
        "wall_s",
        "tip_height_mm",
        "tip_error_vs_baseline",
    ])?;
    let f = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for r in rows {
        csv.write_record([
            r.variant.name.clone(),
            r.variant.method.name().to_string(),
            r.variant.resolution_mm.to_string(),
            r.run.status.name().to_string(),
            r.run.reason.clone(),
            r.stroke_fraction.to_string(),
            r.run.steps.to_string(),
            r.run.wall_s.to_string(),
            f(r.tip_height_mm),
            f(r.tip_error_vs_baseline),
        ])?;
    }
    write_atomic(&dir.join("stability.csv"), &csv.into_inner()?)?;
    let bars: Vec<StabilityBar> = rows
        .iter()
        .map(|r| StabilityBar {
            name: r.variant.name.clone(),
            fraction: r.stroke_fraction,
            outcome: if r.run.status == Status::Completed {
                "completed".into()
            } else {
                outcome_label(&r.run.reason)
            },
            completed: r.run.status == Status::Completed,
            tip_error: r.tip_error_vs_baseline,
        })
        .collect();
    render(dir, "stability", &StabilityFigure { case: case.to_string(), bars })?;
    let mut md = String::new();
    writeln!(md, "# Where each method fails: {case}\n")?;
    writeln!(md, "![stroke reached per variant](stability.png)\n")?;
    writeln!(
        md,
        "| variant | method | what it changes | resolution (mm) | outcome | stroke reached | tip (mm) | tip error vs baseline | wall (s) |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|")?;
    for r in rows {
        let outcome = if r.run.status == Status::Completed {
            "completed".to_string()
        } else {
            format!("{}: {}", r.run.status.name(), r.run.reason)
        };
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.0} % | {} | {} | {:.1} |",
            r.variant.name,
            r.variant.method,
            r.variant.description,
            (r.variant.resolution_mm * 1000.0).round() / 1000.0,
            outcome,
            100.0 * r.stroke_fraction,
            opt(r.tip_height_mm, 3),
            r.tip_error_vs_baseline.map_or("–".into(), |e| format!("{:.1} %", 100.0 * e)),
            r.run.wall_s
        )?;
    }
    writeln!(
        md,
        "\nThe billet is pressed in compression, so SPH's tensile instability hardly shows here; its \
         standard test, the colliding elastic rings (Gray, Monaghan & Swift 2001), has its own report: \
         `ecap-bench stability gray2001-rings` writes `reports/gray2001-rings/stability/`."
    )?;
    write_atomic(&dir.join("table.md"), md.as_bytes())?;
    Ok(())
}

/// The first clause of a failure reason (up to a colon or 40 characters), for the legend.
pub fn outcome_label(reason: &str) -> String {
    let head = reason.split([':', '(']).next().unwrap_or(reason).trim();
    head.chars().take(40).collect()
}
