//! Particle-steps per second of the SPH solver on the ECAP psi = 45° case at 1.0, 0.5 and
//! 0.25 mm spacing, on 1 and 2 threads (`cargo bench -p ecap-sph`).
//!
//! Each measurement sets the billet on the die, advances the piston well into its ramp
//! (warm-up, so contact and neighbour rebuilds are active), then times `STEPS` steps and
//! prints the rate with the share of each solver stage.
//!
//! Then a whole-run figure per integrator: the case at 1.0 mm spacing pressed over
//! `WHOLE_RUN_STROKE_MM` (the head well past the corner, so the shear zone, the contact
//! with both channels and the rebuilds of a deforming billet are all in it), from the
//! resting start, particle-steps/s over the entire run.

use ecap_scene::{Integrator, Quiet, ResolutionName, resolve_case};
use ecap_sph::{Simulation, ecap};
use std::time::Instant;

/// Piston travel of the whole-run figure, mm (half the case's 40 mm stroke).
const WHOLE_RUN_STROKE_MM: f64 = 20.0;
/// Particle spacing of the whole-run figure, mm.
const WHOLE_RUN_SPACING_MM: f64 = 1.0;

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
    whole_runs(&case, max_threads);
}

/// Particle-steps/s over a shortened but fully deformed ECAP run, per integrator.
fn whole_runs(case: &ecap_scene::Case, threads: usize) {
    println!("\nwhole run: dx {WHOLE_RUN_SPACING_MM} mm, stroke {WHOLE_RUN_STROKE_MM} mm, {threads} threads");
    println!(
        "{:>20} {:>9} {:>8} {:>8} {:>16}  stages (share of time)",
        "integrator", "particles", "steps", "wall_s", "particle-steps/s"
    );
    let mut scene = case.scene.clone();
    scene.stroke = WHOLE_RUN_STROKE_MM;
    scene.frames = vec![];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    for integrator in [Integrator::PredictorCorrector, Integrator::KickDriftKick, Integrator::Verlet] {
        let mut settings = case.sph_settings(ResolutionName::Coarse);
        settings.spacing_mm = WHOLE_RUN_SPACING_MM;
        settings.integrator = integrator;
        let res = pool.install(|| ecap_sph::run(&scene, &settings, "bench", &Quiet)).expect("run");
        let c = &res.cost;
        let rate = c.steps as f64 * c.points as f64 / c.wall_s;
        let shares: Vec<String> =
            c.stages.seconds.iter().map(|(k, v)| format!("{k} {:.0}%", 100.0 * v / c.wall_s)).collect();
        println!(
            "{:>20} {:>9} {:>8} {:>8.2} {:>16.3e}  {} ({:?})",
            format!("{integrator:?}"),
            c.points,
            c.steps,
            c.wall_s,
            rate,
            shares.join(", "),
            res.status
        );
    }
}
