//! Times `steps` SPH steps of the ECAP psi = 45° setup at spacing `dx` on the current
//! rayon pool, from the resting start: `--example steps -- [dx] [steps]` (for profiling).

use ecap_scene::{ResolutionName, resolve_case};
use ecap_sph::{Simulation, ecap};

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().expect("number")).collect();
    let case = resolve_case("fagan2012-psi45").expect("case");
    let mut settings = case.sph_settings(ResolutionName::Coarse);
    settings.spacing_mm = a.first().copied().unwrap_or(0.25);
    let steps = a.get(1).copied().unwrap_or(200.0) as u64;
    let mut sim = Simulation::new(ecap::setup(&case.scene, &settings)).expect("setup");
    // On a rayon worker, as the ECAP run loop: stepping from the main thread would time
    // the wake-ups of every parallel region as well.
    let wall = rayon::scope(|_| {
        let t0 = std::time::Instant::now();
        for _ in 0..steps {
            sim.step(f64::INFINITY).expect("step");
        }
        t0.elapsed().as_secs_f64()
    });
    println!(
        "{} particles, {steps} steps, {:.3e} particle-steps/s",
        sim.len(),
        (steps * sim.len() as u64) as f64 / wall
    );
}
