//! Prints one saved `RunResult`'s headline metrics (mean force, ABCD strain, tip height,
//! psi_eff, shear angle) as JSON, without the other method, to compare two builds of a solver:
//! `cargo run --release -p ecap-compare --example metrics_from_json -- CASE RESULT.json`.

use ecap_compare::metrics::{MetricSettings, method_metrics};
use ecap_scene::RunResult;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [case, path] = args.as_slice() else {
        eprintln!("usage: metrics_from_json CASE RESULT.json");
        return ExitCode::from(2);
    };
    let run = || -> Result<String, String> {
        let case = ecap_scene::resolve_case(case).map_err(|e| e.to_string())?;
        let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
        let result: RunResult = serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
        let m = method_metrics(&MetricSettings::from_case(&case), &result);
        let out = serde_json::json!({
            "steps": result.cost.steps,
            "points": result.cost.points,
            "wall_s": result.cost.wall_s,
            "mean_force_n_per_mm": m.mean_force_n_per_mm,
            "abcd_strain": m.abcd.map(|a| a.mean),
            "tip_height_mm": m.tip.map(|t| t.height_mm),
            "psi_eff_deg": m.psi_eff_deg,
            "shear_angle_deg": m.shear.map(|s| s.angle_deg),
        });
        serde_json::to_string_pretty(&out).map_err(|e| e.to_string())
    };
    match run() {
        Ok(m) => {
            println!("{m}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
