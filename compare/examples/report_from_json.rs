//! Writes a comparison report from two saved `RunResult` JSON files (e.g. the runner's
//! cache), without rerunning the solvers:
//! `cargo run --release -p ecap-compare --example report_from_json -- CASE SPH.json FEM.json OUT_DIR`.

use ecap_scene::RunResult;
use std::process::ExitCode;

fn load(path: &str) -> Result<RunResult, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [case, sph, fem, out] = args.as_slice() else {
        eprintln!("usage: report_from_json CASE SPH.json FEM.json OUT_DIR");
        return ExitCode::from(2);
    };
    let run = || -> Result<String, String> {
        let case = ecap_scene::resolve_case(case).map_err(|e| e.to_string())?;
        let (sph, fem) = (load(sph)?, load(fem)?);
        let t0 = std::time::Instant::now();
        let s = ecap_compare::write_report(&case, &sph, &fem, std::path::Path::new(out), None)
            .map_err(|e| e.to_string())?;
        Ok(format!("{} ({:.2} s)", s.gate.message, t0.elapsed().as_secs_f64()))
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
