//! The rings study's table (markdown, CSV), JSON and figures (`reports/gray2001-rings/stability/`).

use super::figures::{HistoryCurve, RingsHistoryFigure, RingsSnapshotFigure};
use super::{BROKEN, RingsRow};
use crate::studies::render_png;
use anyhow::Result;
use ecap_scene::RingsCase;
use ecap_scene::io::write_atomic;
use ecap_sph::rings::RingsRun;
use std::fmt::Write as _;
use std::path::Path;

/// The table (markdown, CSV), JSON and figures of the rings study.
pub(super) fn write_report(case: &RingsCase, rows: &[RingsRow], runs: &[RingsRun], dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join("stability.json"), &serde_json::to_vec_pretty(rows)?)?;
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record([
        "variant",
        "artificial_stress",
        "gradient_correction",
        "status",
        "reason",
        "time_fraction",
        "particles",
        "steps",
        "wall_s",
        "final_velocity_ratio",
        "final_kinetic_ratio",
        "final_pieces",
        "max_pieces",
        "min_largest_piece",
        "max_abs_energy_residual",
        "rebounded",
        "broke",
    ])?;
    for r in rows {
        csv.write_record([
            r.variant.name.clone(),
            r.variant.settings.artificial_stress.to_string(),
            r.variant.settings.gradient_correction.to_string(),
            r.status.name().to_string(),
            r.reason.clone(),
            r.time_fraction.to_string(),
            r.particles.to_string(),
            r.steps.to_string(),
            r.wall_s.to_string(),
            r.final_velocity_ratio.to_string(),
            r.final_kinetic_ratio.to_string(),
            r.final_pieces.to_string(),
            r.max_pieces.to_string(),
            r.min_largest_piece.to_string(),
            r.max_abs_energy_residual.to_string(),
            r.rebounded.to_string(),
            r.broke.to_string(),
        ])?;
    }
    write_atomic(&dir.join("stability.csv"), &csv.into_inner()?)?;

    // One pressure scale for every snapshot, so the variants compare by colour.
    let mut all: Vec<f64> =
        runs.iter().flat_map(|r| r.frames.iter().flat_map(|f| f.pressure.iter().map(|p| p.abs()))).collect();
    all.sort_by(f64::total_cmp);
    let p_max = all.get((all.len() as f64 * 0.98) as usize).copied().unwrap_or(1.0).max(1e-9);
    for (row, run) in rows.iter().zip(runs) {
        let title =
            format!("{}: {} (particles coloured by pressure; x, y in mm)", row.variant.name, row.verdict());
        render_png(dir, &format!("rings-{}", row.variant.name), &RingsSnapshotFigure { run, title, p_max })?;
    }
    let curves: Vec<HistoryCurve> = rows
        .iter()
        .zip(runs)
        .map(|(r, run)| HistoryCurve { name: &r.variant.name, samples: &run.history })
        .collect();
    render_png(dir, "history", &RingsHistoryFigure { curves })?;

    let f = &case.file;
    let r = &f.rings;
    let mut md = String::new();
    writeln!(md, "# Colliding elastic rings: {}\n", f.name)?;
    writeln!(md, "{} ({}).\n", f.description, f.source)?;
    writeln!(
        md,
        "Two rings (radii {} / {} mm, gap {} mm) meet head-on at ±{:.3} of the bulk sound speed \
         (±{:.0} m/s each); ν = {}, spacing {} mm, h/dx = {}, {:?} kernel, run to {:.0} µs. Both rings \
         are one SPH body, as in the paper. A ring's pieces are its particles connected by links \
         shorter than {} dx; it has *broken* when its largest piece holds under {:.0} % of it, and \
         has *bounced* when its centre of mass moves away at more than a third of the impact speed.\n",
        r.inner_radius_mm,
        r.outer_radius_mm,
        r.gap_mm,
        r.speed_over_bulk_sound_speed,
        case.speed / 1000.0,
        f.material.poisson_ratio,
        f.resolution.spacing_mm,
        f.sph.smoothing_ratio,
        f.sph.kernel,
        1e6 * r.end_time_s,
        ecap_sph::rings::LINK_RATIO,
        100.0 * BROKEN,
    )?;
    writeln!(
        md,
        "| variant | what it changes | outcome | v_left/u0 at end | KE/KE0 at end | pieces at end (most) | smallest largest piece | energy residual (max) | steps | wall (s) |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|")?;
    for r in rows {
        writeln!(
            md,
            "| {} | {} | {} | {:+.3} | {:.3} | {} ({}) | {:.1} % | {:.2} % | {} | {:.1} |",
            r.variant.name,
            r.variant.description,
            r.verdict(),
            r.final_velocity_ratio,
            r.final_kinetic_ratio,
            r.final_pieces,
            r.max_pieces,
            100.0 * r.min_largest_piece,
            100.0 * r.max_abs_energy_residual,
            r.steps,
            r.wall_s
        )?;
    }
    writeln!(md, "\n## Rebound and pieces over time\n\n![history](history.png)\n")?;
    for r in rows {
        writeln!(md, "## {}\n\n![{}](rings-{}.png)\n", r.variant.name, r.variant.name, r.variant.name)?;
    }
    write_atomic(&dir.join("table.md"), md.as_bytes())?;
    Ok(())
}
