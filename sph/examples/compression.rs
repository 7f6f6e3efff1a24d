//! Plane-strain compression of a block between frictionless plates: mean axial stress,
//! plastic-strain spread and velocity noise against travel.
//! `--example compression -- [key=value ...]`: `dx`, `h` (hardening MPa), `eps`, `alpha`,
//! `beta`, `k`, `cubic=1`, `xsph`, `cfl`, `speed` (mm/s), `contact`; with `MAP=1` in the
//! environment it also prints a character map of the plastic strain.

use ecap_scene::{Material, SphSettings};
use ecap_sph::{Body, Motion, Setup, Simulation, Wall};

fn main() {
    let mut settings = SphSettings { spacing_mm: 0.2, ..SphSettings::default() };
    let (mut hmod, mut speed) = (0.0, 2000.0);
    for kv in std::env::args().skip(1) {
        let (k, v) = kv.split_once('=').expect("key=value");
        let x: f64 = v.parse().expect("number");
        match k {
            "dx" => settings.spacing_mm = x,
            "h" => hmod = x,
            "eps" => settings.artificial_stress = x,
            "alpha" => settings.viscosity_alpha = x,
            "beta" => settings.viscosity_beta = x,
            "k" => settings.smoothing_ratio = x,
            "cubic" => settings.kernel = ecap_scene::Kernel::CubicSpline,
            "xsph" => settings.xsph = x,
            "cfl" => settings.cfl = x,
            "speed" => speed = x,
            "contact" => settings.contact_stiffness = x,
            _ => panic!("unknown key {k}"),
        }
    }
    let m = Material {
        density: 8.96e-9,
        youngs_modulus: 124e3,
        poisson_ratio: 0.33,
        yield_stress: 400.0,
        hardening_modulus: hmod,
    };
    let size = 4.0;
    let motion = Motion { speed, ramp_time: 2.0 * 0.05 / speed };
    let body = Body::rectangle([0.0, 0.0], size, size, settings.spacing_mm);
    let setup = Setup {
        material: m,
        settings,
        body: body.particles(),
        walls: vec![
            Wall::Plate { point: [0.0, 0.0], normal: [0.0, -1.0], motion: Motion::FIXED },
            Wall::Plate { point: [0.0, size], normal: [0.0, 1.0], motion },
        ],
        friction: Vec::new(),
    };
    let mut sim = Simulation::new(setup).unwrap();
    let map = std::env::var("MAP").is_ok();
    for travel in [0.2, 0.4, 0.6, 0.8, 1.0] {
        let t = motion.time_at(travel);
        while sim.time() < t * (1.0 - 1e-12) {
            if let Err(e) = sim.step(t - sim.time()) {
                println!("failed: {}", e.reason);
                return;
            }
        }
        let gap = size - travel;
        let area: f64 = (0..sim.len()).map(|a| sim.volume(a)).sum();
        let rate = motion.velocity(sim.time()) / gap;
        let xc = sim.positions().iter().map(|p| p[0]).sum::<f64>() / sim.len() as f64;
        let noise = ((0..sim.len())
            .map(|a| {
                let (x, v) = (sim.positions()[a], sim.velocities()[a]);
                (v[0] - rate * (x[0] - xc)).powi(2) + (v[1] + rate * x[1]).powi(2)
            })
            .sum::<f64>()
            / sim.len() as f64)
            .sqrt();
        let eps = sim.plastic_strain();
        let (lo, hi) = eps.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
        let mean = eps.iter().sum::<f64>() / eps.len() as f64;
        let exact = 2.0 / 3f64.sqrt() * (size / gap).ln();
        println!(
            "travel {travel:.1}: mean axial {:6.1} MPa  eps_p mean {mean:.4} [{lo:.4}, {hi:.4}] (kinematic {exact:.4})  v-noise {noise:6.0} mm/s (plate {speed})",
            sim.wall_force(1) / (area / gap)
        );
        let rows: Vec<String> = [0, 1, 2, body.ny / 4, body.ny / 2]
            .iter()
            .map(|&j| {
                let f: f64 = (0..body.nx)
                    .map(|i| -sim.stress(body.index(i, j))[1] * sim.volume(body.index(i, j)))
                    .sum();
                format!("row {j}: {:.1}", f / (gap / body.ny as f64) / (area / gap))
            })
            .collect();
        println!("    section stress (mean -sigma_yy): {}", rows.join(", "));
        let j = body.ny / 2;
        let cols: Vec<String> = (0..body.nx)
            .step_by(2)
            .map(|i| {
                let s = sim.stress(body.index(i, j));
                let p = -(s[0] + s[1] + s[2]) / 3.0;
                format!("{:.0}/{:.0}/{:.0}", s[0], s[1], s[2] + p)
            })
            .collect();
        println!("    mid row sxx/syy/Szz: {}", cols.join(" "));
        if map {
            for j in (0..body.ny).rev().step_by(2) {
                let row: String = (0..body.nx)
                    .map(|i| {
                        let e = eps[body.index(i, j)] / exact;
                        if e < 0.25 {
                            '.'
                        } else if e < 0.75 {
                            'o'
                        } else if e < 1.5 {
                            'O'
                        } else {
                            '#'
                        }
                    })
                    .collect();
                println!("    {row}");
            }
        }
    }
}
