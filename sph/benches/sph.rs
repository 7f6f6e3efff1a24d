//! Particle-steps per second of the SPH solver on the ECAP psi = 45° case at 1.0, 0.5 and
//! 0.25 mm spacing, on 1 and 2 threads (`cargo bench -p ecap-sph`).
//!
//! Each measurement sets the billet on the die, advances the piston well into its ramp
//! (warm-up, so contact and neighbour rebuilds are active), then times `STEPS` steps and
//! prints the rate with the share of each solver stage.

use ecap_scene::{ResolutionName, resolve_case};
use ecap_sph::{Simulation, ecap};
use std::time::Instant;

const STEPS: u64 = 400;
const WARMUP: u64 = 50;

fn main() {
    let case = resolve_case("fagan2012-psi45").expect("bundled case");
    let max_threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(2);
    println!(
        "{:>8} {:>7} {:>9} {:>8} {:>14}  stages (share of time)",
        "dx_mm", "threads", "particles", "steps", "particle-steps/s"
    );
    for dx in [1.0, 0.5, 0.25] {
        for threads in 1..=max_threads {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            pool.install(|| {
                let mut settings = case.sph_settings(ResolutionName::Coarse);
                settings.spacing_mm = dx;
                let mut sim = Simulation::new(ecap::setup(&case.scene, &settings)).expect("setup");
                for _ in 0..WARMUP {
                    sim.step(f64::INFINITY).expect("warm-up step");
                }
                let before = sim.stage_timers();
                let t0 = Instant::now();
                for _ in 0..STEPS {
                    sim.step(f64::INFINITY).expect("step");
                }
                let wall = t0.elapsed().as_secs_f64();
                let after = sim.stage_timers();
                let rate = (STEPS as f64 * sim.len() as f64) / wall;
                let shares: Vec<String> = after
                    .seconds
                    .iter()
                    .map(|(k, v)| {
                        format!("{k} {:.0}%", 100.0 * (v - before.seconds.get(k).unwrap_or(&0.0)) / wall)
                    })
                    .collect();
                println!(
                    "{dx:>8.3} {threads:>7} {:>9} {STEPS:>8} {:>14.3e}  {}",
                    sim.len(),
                    rate,
                    shares.join(", ")
                );
            });
        }
    }
}
