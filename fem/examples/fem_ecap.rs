//! Runs one ECAP case with the FEM and prints the cost breakdown (release timing for the
//! performance report): `cargo run --release -p ecap-fem --example fem_ecap -- CASE H [q4]`;
//! `FEM_STROKE=3` shortens the stroke to 3 mm, `FEM_INCREMENT_RATIO=0.5` sets the largest
//! increment to half an element, `FEM_VERBOSE=1` prints every increment.

use ecap_scene::{Element, Progress, ResolutionName, resolve_case};

struct Print;

impl Progress for Print {
    fn update(&self, reached: f64, total: f64, message: &str) {
        if std::env::var_os("FEM_VERBOSE").is_some() {
            eprintln!("{reached:8.4}/{total} {message}");
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mut case = resolve_case(args.get(1).map_or("fagan2012-psi45", |s| s.as_str()))?;
    if let Some(s) = std::env::var_os("FEM_STROKE") {
        case.scene.stroke = s.to_string_lossy().parse()?;
    }
    let mut settings = case.fem_settings(ResolutionName::Coarse);
    if let Some(h) = args.get(2) {
        settings.element_mm = h.parse()?;
    }
    if let Some(r) = std::env::var_os("FEM_INCREMENT_RATIO") {
        settings.increment_ratio = r.to_string_lossy().parse()?;
    }
    if args.get(3).is_some_and(|s| s == "q4") {
        settings.element = Element::Q4;
    }
    let r = ecap_fem::run(&case.scene, &settings, &case.file.name, &Print)?;
    println!("case {} h {} mm: {:?} {}", r.case, r.resolution_mm, r.status, r.reason);
    println!(
        "stroke {:.3}/{} mm, increments {}, Newton iterations {}, GMRES iterations {}, factorisations {}, \
         elements {}, dofs {}, threads {}",
        r.stroke_reached_mm,
        r.stroke_mm,
        r.cost.steps,
        r.cost.iterations,
        r.cost.linear_iterations,
        r.cost.factorisations,
        r.cost.points,
        r.cost.dofs,
        r.cost.threads
    );
    println!("wall {:.2} s, peak memory {:.1} MB", r.cost.wall_s, r.cost.peak_memory_bytes as f64 / 1e6);
    println!("mean force over the second half {:?} N/mm", r.summary().mean_force_n_per_mm);
    for (k, v) in &r.cost.stages.seconds {
        println!("  {k:14} {v:8.3} s  ({:.3} ms per iteration)", 1e3 * v / (r.cost.iterations.max(1) as f64));
    }
    for h in r.history.iter().step_by((r.history.len() / 20).max(1)) {
        println!(
            "  s {:7.3} mm  F {:9.1} N/mm  Wp {:10.1}  Wext {:10.1}",
            h.stroke_mm, h.force_n_per_mm, h.plastic_work, h.external_work
        );
    }
    if let Some(f) = r.final_frame() {
        let lead = &r.surfaces.leading_face;
        let tip = lead
            .iter()
            .map(|&n| f.points.position[n as usize])
            .fold([f64::MIN, 0.0], |a, p| if p[0] > a[0] { p } else { a });
        let pmax = f.points.eps_p.iter().cloned().fold(0.0, f64::max);
        println!("final frame at {:.3} mm: leading-face front {:?}, max eps_p {:.3}", f.stroke_mm, tip, pmax);
    }
    Ok(())
}
