//! One SPH ECAP run from the command line, printing the summary and tip region:
//! `cargo run --release -p ecap-sph --example ecap_run -- [case] [spacing_mm] [speed_mm_s] [threads]`.

use ecap_scene::{Quiet, ResolutionName, resolve_case};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = resolve_case(args.get(1).map_or("fagan2012-psi45", |s| s.as_str())).expect("case");
    let mut settings = case.sph_settings(ResolutionName::Coarse);
    if let Some(dx) = args.get(2).and_then(|s| s.parse().ok()) {
        settings.spacing_mm = dx;
    }
    let mut scene = case.scene.clone();
    if let Some(v) = args.get(3).and_then(|s| s.parse().ok()) {
        scene.piston_speed = v;
    }
    let threads = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let res = pool.install(|| ecap_sph::run(&scene, &settings, &case.file.name, &Quiet)).unwrap();
    let s = res.summary();
    println!("{}", serde_json::to_string_pretty(&s).unwrap());
    for h in res.history.iter().step_by(40) {
        println!(
            "stroke {:7.3} force {:9.1} KE {:10.4e} Wp {:10.4e} Wext {:10.4e}",
            h.stroke_mm, h.force_n_per_mm, h.kinetic, h.plastic_work, h.external_work
        );
    }
    if let Some(f) = res.final_frame() {
        let lf = &res.surfaces.leading_face;
        println!("leading face at stroke {:.2}:", f.stroke_mm);
        for &i in lf {
            let p = f.points.position[i as usize];
            println!("  {:8.3} {:8.3}  eps {:.3}", p[0], p[1], f.points.eps_p[i as usize]);
        }
        let die = &scene.die;
        let worst = f.points.position.iter().map(|p| die.distance(*p)).fold(f64::NEG_INFINITY, f64::max);
        println!("max signed distance to die {worst:.4} mm");
    }
}
