//! Writing the sweep's table (markdown, CSV), JSON and charts (`reports/<case>/sweep/`).

use super::figures::{CostPoint, ErrorCostFigure};
use super::{HEADLINE_METRICS, Headline, Sweep};
use crate::studies::opt;
use anyhow::Result;
use ecap_compare::figures::render;
use ecap_scene::Status;
use ecap_scene::io::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// Writes the sweep's table (markdown and CSV), JSON and one chart per headline metric.
pub fn write_sweep(sweep: &Sweep, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join("sweep.json"), &serde_json::to_vec_pretty(sweep)?)?;
    write_atomic(&dir.join("reference.json"), &serde_json::to_vec_pretty(&sweep.estimates)?)?;

    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record([
        "method",
        "resolution_mm",
        "points",
        "steps",
        "iterations",
        "wall_s",
        "peak_memory_bytes",
        "status",
        "reason",
        "stroke_reached_mm",
        "tip_height_mm",
        "abcd_strain",
        "mean_force_n_per_mm",
        "field_l2_vs_finest",
    ])?;
    for r in &sweep.rungs {
        let m = &r.metrics;
        let f = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        csv.write_record([
            r.method.name().to_string(),
            r.resolution_mm.to_string(),
            r.run.points.to_string(),
            r.run.steps.to_string(),
            r.run.iterations.to_string(),
            r.run.wall_s.to_string(),
            r.run.peak_memory_bytes.to_string(),
            r.run.status.name().to_string(),
            r.run.reason.clone(),
            r.run.stroke_reached_mm.to_string(),
            f(m.tip_height_mm),
            f(m.abcd_strain),
            f(m.mean_force_n_per_mm),
            f(m.field_l2_vs_finest),
        ])?;
    }
    write_atomic(&dir.join("table.csv"), &csv.into_inner()?)?;

    let mut md = String::new();
    writeln!(md, "# Speed against accuracy: {}\n", sweep.case)?;
    writeln!(
        md,
        "Each method at each rung of its ladder. Errors are relative, against the method's own finest \
         completed run (left panels, circles SPH, triangles FEM) and (right panels) against the converged FEM \
         value of the metric (below) with its uncertainty drawn dashed, or, where the sweep has none, against the \
         analytical or paper value.\n"
    )?;
    writeln!(
        md,
        "| method | resolution (mm) | points | steps | Newton it. | wall (s) | process peak memory (MB) | status | tip (mm) | ABCD PEEQ | mean force (N/mm) | field L2 vs finest |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|")?;
    for r in &sweep.rungs {
        // A failed run's metrics describe a partial stroke: in the CSV and JSON only.
        let m = if r.run.status == Status::Completed { &r.metrics } else { &Headline::default() };
        let status = crate::studies::status_cell(&r.run);
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.1} | {:.0} | {} | {} | {} | {} | {} |",
            r.method,
            r.resolution_mm,
            r.run.points,
            r.run.steps,
            r.run.iterations,
            r.run.wall_s,
            r.run.peak_memory_bytes as f64 / 1e6,
            status,
            opt(m.tip_height_mm, 3),
            opt(m.abcd_strain, 3),
            opt(m.mean_force_n_per_mm, 0),
            opt(m.field_l2_vs_finest, 3)
        )?;
    }
    writeln!(md, "\n## Observed order of convergence (three finest completed rungs)\n")?;
    writeln!(md, "| method | metric | order p | Richardson value |")?;
    writeln!(md, "|---|---|---|---|")?;
    for o in &sweep.orders {
        match o.fit {
            Some(f) => {
                writeln!(md, "| {} | {} | {:.2} | {:.4} |", o.method, o.metric, f.order, f.extrapolated)?
            }
            None => {
                writeln!(md, "| {} | {} | – (not monotone or fewer than 3 rungs) | – |", o.method, o.metric)?
            }
        }
    }
    writeln!(md, "\n## Converged values and their uncertainty (Roache's GCI, `reference.json`)\n")?;
    writeln!(
        md,
        "From the three finest completed rungs: the observed order p, the Richardson value, and \
         GCI_fine = 1.25 |f2 − f1| / |f1| / (r^p − 1), the relative band around the finest value that holds \
         the converged one. With no order (two rungs, or oscillating ones) the band is three times the \
         spread. *Asymptotic* means monotone with {} ≤ p ≤ {}; otherwise the reference is the finest value and the band \
         is only indicative. `compare` reads the FEM values as the reference.\n",
        ecap_compare::convergence::ASYMPTOTIC_ORDERS.0,
        ecap_compare::convergence::ASYMPTOTIC_ORDERS.1
    )?;
    writeln!(
        md,
        "| method | metric | finest (h mm) | order p | Richardson | GCI_fine | band | Roache ratio | asymptotic | reference |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|")?;
    for (method, per) in &sweep.estimates.estimates {
        for (metric, e) in per {
            writeln!(
                md,
                "| {method} | {metric} | {:.4} ({}) | {} | {} | {:.2} % | [{:.4}, {:.4}] | {} | {} | {:.4} |",
                e.finest,
                e.finest_h_mm,
                opt(e.order, 2),
                opt(e.extrapolated, 4),
                100.0 * e.gci_fine,
                e.band[0],
                e.band[1],
                opt(e.asymptotic_ratio, 3),
                if e.asymptotic { "yes" } else { "no" },
                e.value
            )?;
        }
    }
    if !sweep.references.is_empty() {
        writeln!(md, "\n## Analytical and paper values\n")?;
        for (k, (v, src)) in &sweep.references {
            writeln!(md, "- `{k}` = {v:.4} ({src})")?;
        }
    }
    writeln!(md, "\n## Charts\n")?;
    for (key, label) in HEADLINE_METRICS {
        let fem_ref = sweep.fem_reference(key);
        let reference = if let Some(e) = fem_ref {
            Some(format!("the converged FEM value {}", e.describe(3)))
        } else if *key == "field_l2_vs_finest" {
            None
        } else {
            let per_method: Vec<String> = ["sph", "fem"]
                .iter()
                .filter_map(|m| {
                    sweep.references.get(&format!("{m}:{key}")).map(|(v, _)| format!("{m} {v:.3}"))
                })
                .collect();
            let same = ["sph", "fem"]
                .iter()
                .filter_map(|m| sweep.references.get(&format!("{m}:{key}")))
                .map(|(v, src)| (v.to_bits(), src))
                .collect::<std::collections::BTreeSet<_>>();
            match same.len() {
                0 => None,
                1 => same.iter().next().map(|(_, src)| src.to_string()),
                _ => Some(format!("paper values ({})", per_method.join(", "))),
            }
        };
        let fig = ErrorCostFigure {
            metric: label.to_string(),
            reference,
            band: fem_ref.map(|e| e.gci_fine),
            points: sweep
                .rungs
                .iter()
                .filter(|r| r.run.status == Status::Completed)
                .map(|r| CostPoint {
                    method: r.method,
                    resolution_mm: r.resolution_mm,
                    wall_s: r.run.wall_s,
                    vs_finest: r.error_vs_finest.get(*key).copied().filter(|e| *e > 0.0),
                    vs_reference: r.error_vs_reference.get(*key).copied(),
                })
                .collect(),
        };
        let name = format!("error_vs_cost_{key}");
        render(dir, &name, &fig)?;
        writeln!(md, "![{label}]({name}.png)\n")?;
    }
    write_atomic(&dir.join("table.md"), md.as_bytes())?;
    Ok(())
}
