//! FEM cost ladder (issue #11): every rung of each case in its own process (so the peak
//! memory is the rung's), printing DOFs, increments, Newton iterations, seconds per stage,
//! wall, peak memory and the physics checks (mean force over the second half, ABCD strain,
//! piston work against plastic + elastic work).
//!
//! `cargo run --release -p ecap-fem --example fem_ladder -- [CASES] [RUNGS] [STROKE]`, e.g.
//! `... -- fagan2012-psi45,fagan2012-psi0 2,1,0.5,0.25` (defaults: the three bundled ECAP
//! cases at 2, 1, 0.5, 0.25 mm, full stroke).

use ecap_scene::{Quiet, ResolutionName, Status, resolve_case};
use std::process::Command;

const CASES: &str = "fagan2012-psi45,fagan2012-psi0,fagan2012-psi0-hardening";
const RUNGS: &str = "2,1,0.5,0.25";

fn one(case_name: &str, h: f64, stroke: Option<f64>) -> Result<(), Box<dyn std::error::Error>> {
    let mut case = resolve_case(case_name)?;
    if let Some(s) = stroke {
        case.scene.stroke = s;
    }
    let mut settings = case.fem_settings(ResolutionName::Coarse);
    settings.element_mm = h;
    let r = ecap_fem::run(&case.scene, &settings, &case.file.name, &Quiet)?;
    let sc = &case.scene;
    let mean = r.summary().mean_force_n_per_mm.unwrap_or(f64::NAN);
    let abcd = match (r.final_frame(), case.file.regions.abcd) {
        (Some(f), Some(band)) => ecap_compare::abcd::abcd_strain(f, band, sc.billet_origin[1], &sc.die)
            .map_or(f64::NAN, |a| a.mean),
        _ => f64::NAN,
    };
    let last = r.history.last().copied().unwrap_or_default();
    let we = r.final_frame().map_or(0.0, |f| {
        ecap_compare::energy_balance::elastic_energy(
            f,
            sc.material.bulk_modulus(),
            sc.material.shear_modulus(),
        )
    });
    let balance =
        (last.external_work - last.plastic_work - we - last.kinetic) / last.external_work.max(1e-300);
    let st = &r.cost.stages.seconds;
    let sec = |k: &str| st.get(k).copied().unwrap_or(0.0);
    println!(
        "{:26} {:6} {:9} {:6.2} {:7} {:6} {:7} {:7} {:6} {:8.1} {:8.1} {:8.1} {:8.1} {:8.1} {:8.1} {:8.1} {:7.0} {:6.3} {:+7.4}{}",
        r.case,
        h,
        format!("{:?}", r.status),
        r.stroke_reached_mm,
        r.cost.dofs,
        r.cost.steps,
        r.cost.iterations,
        r.cost.linear_iterations,
        r.cost.factorisations,
        sec("assembly"),
        sec("contact"),
        sec("factorisation"),
        sec("solve"),
        sec("stress"),
        r.cost.wall_s - st.values().sum::<f64>(),
        r.cost.wall_s,
        r.cost.peak_memory_bytes as f64 / 1e6,
        mean / 1e3,
        balance,
        if r.status == Status::Completed { String::new() } else { format!("  {}", r.reason) }
    );
    println!("    ABCD strain {abcd:.4}, mean force {mean:.1} N/mm, elastic energy {we:.1} N mm/mm");
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).is_some_and(|a| a == "--one") {
        let stroke = args.get(4).map(|s| s.parse()).transpose()?;
        return one(&args[2], args[3].parse()?, stroke);
    }
    let cases = args.get(1).map_or(CASES, |s| s.as_str());
    let rungs = args.get(2).map_or(RUNGS, |s| s.as_str());
    let stroke = args.get(3);
    println!(
        "{:26} {:>6} {:9} {:>6} {:>7} {:>6} {:>7} {:>7} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>6} {:>7}",
        "case",
        "h mm",
        "status",
        "stroke",
        "dofs",
        "incr",
        "newton",
        "gmres",
        "fact",
        "assembly",
        "contact",
        "factor",
        "solve",
        "stress",
        "other",
        "wall s",
        "peak MB",
        "F kN",
        "balance"
    );
    let me = std::env::current_exe()?;
    for case in cases.split(',') {
        for h in rungs.split(',') {
            let mut cmd = Command::new(&me);
            cmd.args(["--one", case, h]);
            if let Some(s) = stroke {
                cmd.arg(s);
            }
            let status = cmd.status()?;
            if !status.success() {
                println!("{case} {h}: the rung's process failed ({status})");
            }
        }
    }
    Ok(())
}
