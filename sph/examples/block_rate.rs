//! Particle-steps per second of the SPH step loop on a free 2D elastoplastic block, the
//! counterpart of the LAMMPS ULSPH block of `scripts/lammps-bench` (same lattice, material,
//! kernel support and initial velocity field).
//!
//! `--example block_rate -- [key=value ...]`: `n` (particles per side, 110), `dx` (mm,
//! 0.25), `k` (h / dx; default the case's), `steps` (400), `rate` (1/s, 5000: the initial
//! field v = rate (x - xc, -(y - yc))), `eps` (artificial stress), `integrator` (as in the
//! case file: `predictor_corrector` or `kick_drift_kick`; default the case's). The material
//! and every other setting are the bundled `fagan2012-psi45` case's. Only the step loop is
//! timed (the set-up's neighbour list and first evaluation are not, as LAMMPS's loop time
//! leaves out its set-up); threads are the rayon pool's (`RAYON_NUM_THREADS`). Prints one
//! `key=value` line for the script.

use ecap_scene::{Integrator, ResolutionName, resolve_case};
use ecap_sph::cell_list::NeighbourList;
use ecap_sph::{Body, Setup, Simulation};
use serde::Deserialize;
use std::time::Instant;

fn main() {
    let case = resolve_case("fagan2012-psi45").expect("bundled case");
    let mut settings = case.sph_settings(ResolutionName::Coarse);
    settings.spacing_mm = 0.25;
    let (mut n, mut steps, mut rate) = (110usize, 400u64, 5000.0);
    for kv in std::env::args().skip(1) {
        let (k, v) = kv.split_once('=').expect("key=value");
        match k {
            "integrator" => {
                // The case file's spelling (`sph.integrator`), read by the schema's own parser.
                let de = serde::de::value::StrDeserializer::<serde::de::value::Error>::new(v);
                settings.integrator = Integrator::deserialize(de).expect("an sph.integrator name")
            }
            _ => {
                let x: f64 = v.parse().expect("number");
                match k {
                    "n" => n = x as usize,
                    "dx" => settings.spacing_mm = x,
                    "k" => settings.smoothing_ratio = x,
                    "steps" => steps = x as u64,
                    "rate" => rate = x,
                    "eps" => settings.artificial_stress = x,
                    _ => panic!("unknown key {k}"),
                }
            }
        }
    }
    let dx = settings.spacing_mm;
    let side = n as f64 * dx;
    let body = Body::rectangle([0.0, 0.0], side, side, dx);
    let setup = Setup {
        material: case.scene.material,
        settings: settings.clone(),
        body: body.particles(),
        walls: vec![],
        friction: Vec::new(),
    };
    let mut sim = Simulation::new(setup).expect("setup");
    let c = 0.5 * side;
    sim.set_velocity(|x| [rate * (x[0] - c), -rate * (x[1] - c)]);
    let support = 2.0 * sim.smoothing_length();
    let before = mean_neighbours(sim.positions(), support, dx);

    let (t0, cpu0) = (Instant::now(), cpu_seconds());
    for _ in 0..steps {
        sim.step(f64::INFINITY).expect("step");
    }
    let wall = t0.elapsed().as_secs_f64();
    let threads = rayon::current_num_threads();
    // CPU seconds of the loop over (wall x threads): how much of its cores a contended run got.
    let cpu_share = match (cpu0, cpu_seconds()) {
        (Some(a), Some(b)) => format!("{:.3}", (b - a) / (wall * threads as f64)),
        _ => "nan".into(),
    };

    let after = mean_neighbours(sim.positions(), support, dx);
    let eps = sim.plastic_strain();
    let eps_mean = eps.iter().sum::<f64>() / eps.len() as f64;
    let eps_max = eps.iter().copied().fold(0.0, f64::max);
    println!(
        "particles={} threads={} integrator={:?} k={} support_mm={support:.6} steps={steps} wall_s={wall:.4} \
         rate={:.4e} neighbours_start={before:.2} neighbours_end={after:.2} eps_p_mean={eps_mean:.4e} \
         eps_p_max={eps_max:.4e} rebuilds={} sim_time_s={:.4e} cpu_share={cpu_share}",
        sim.len(),
        threads,
        settings.integrator,
        settings.smoothing_ratio,
        (steps * sim.len() as u64) as f64 / wall,
        sim.rebuilds(),
        sim.time()
    );
}

/// Mean number of other particles closer than `radius` (the kernel support), per particle:
/// what LAMMPS's `compute smd/ulsph/num/neighs` counts. `dx` is the lattice spacing (the
/// half list gets twice the slots a square lattice of it needs, as the solver's does).
fn mean_neighbours(x: &[[f64; 2]], radius: f64, dx: f64) -> f64 {
    let stride = (2.0 * std::f64::consts::PI * radius * radius / (dx * dx)).ceil() as usize + 8;
    let mut nl = NeighbourList::new(x.len(), radius, stride);
    nl.rebuild(x).expect("neighbour slots");
    2.0 * nl.pairs_of(0, x.len()) as f64 / x.len() as f64
}

/// User plus system CPU seconds of this process, all threads (Linux `/proc/self/stat`, in
/// USER_HZ = 100 ticks a second); `None` where that file is missing.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name, which is in parentheses and may contain spaces.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}
