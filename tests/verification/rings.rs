//! The colliding rings of Gray, Monaghan & Swift (2001) at the bundled 1 mm spacing: with
//! artificial stress the rings bounce apart whole, without it they do not bounce and break
//! up (the tensile instability). The whole study then writes every table and figure.

use ecap_bench::studies::rings::{BROKEN, REBOUND, rings_matrix, rings_stability};
use ecap_scene::{AnyCase, RingsCase, Status, resolve_any};

fn case() -> RingsCase {
    match resolve_any("gray2001-rings").expect("bundled rings case") {
        AnyCase::Rings(r) => *r,
        AnyCase::Ecap(_) => panic!("gray2001-rings is not a rings case"),
    }
}

#[test]
fn rings_bounce_whole_with_artificial_stress_and_break_without() {
    let case = case();
    let matrix = rings_matrix(&case);
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("rings");
    let _ = std::fs::remove_dir_all(&dir);
    let rows = rings_stability(&case, &dir, 1, 2, true).unwrap();
    assert_eq!(rows.len(), matrix.len());
    let row = |name: &str| rows.iter().find(|r| r.variant.name == name).unwrap();
    let base = row("baseline");
    assert_eq!(base.status, Status::Completed);
    // GMS 2001: the rings rebound; here at about 3/4 of the impact speed (AV and XSPH dissipate).
    assert!(base.final_velocity_ratio < REBOUND, "{}", base.final_velocity_ratio);
    assert_eq!(base.max_pieces, 2, "a ring shed particles with artificial stress");
    let bare = row("no-artificial-stress");
    assert!(bare.final_velocity_ratio > REBOUND, "{}", bare.final_velocity_ratio);
    assert!(bare.min_largest_piece < BROKEN, "{}", bare.min_largest_piece);
    // The kinetic energy the bare rings lose is not given back: they stick.
    assert!(bare.final_kinetic_ratio < 0.5 * base.final_kinetic_ratio);
    for f in ["table.md", "stability.csv", "stability.json", "history.png"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    for v in &matrix {
        let png = dir.join(format!("rings-{}.png", v.name));
        assert!(std::fs::metadata(&png).map(|m| m.len() > 20_000).unwrap_or(false), "{png:?}");
    }
}

#[test]
fn a_ring_run_conserves_momentum() {
    let case = case();
    let mut s = case.sph_settings();
    s.spacing_mm = 2.5;
    let setup = ecap_sph::rings::setup(&case, &s);
    let n = setup.body.len();
    let mut sim = ecap_sph::Simulation::new(setup).unwrap();
    let u0 = case.speed;
    sim.set_velocity(|x| [if x[0] < 0.0 { u0 } else { -u0 }, 0.0]);
    while sim.time() < 1e-4 {
        sim.step(1.0).unwrap();
    }
    // Equal and opposite rings: total momentum stays zero to round-off (pair forces are antisymmetric).
    let p: f64 = sim.velocities().iter().zip(sim.masses()).map(|(v, m)| m * v[0]).sum();
    let scale = sim.masses()[0] * u0 * n as f64;
    assert!(p.abs() < 1e-9 * scale, "x momentum {p:e} of scale {scale:e}");
}

/// Issue 13: the colliding rings are elastic (no plastic work, no walls), so the initial
/// kinetic energy stays in the kinetic, elastic, viscous and artificial-stress terms: under
/// each integrator their sum stays within 1 % of it at every sample through the impact
/// and the rebound (2 mm spacing, the case's other numerics, XSPH included).
#[test]
fn issue13_rings_energy_balance_closes() {
    let case = case();
    for integrator in [
        ecap_scene::Integrator::PredictorCorrector,
        ecap_scene::Integrator::KickDriftKick,
        ecap_scene::Integrator::Verlet,
    ] {
        let mut s = case.sph_settings();
        s.spacing_mm = 2.0;
        s.integrator = integrator;
        let run = ecap_sph::rings::run(&case, &s, &ecap_scene::Quiet).unwrap();
        assert_eq!(run.status, Status::Completed, "{integrator:?}: {}", run.reason);
        let e = run.last().unwrap().energy;
        let share = |v: f64| 100.0 * v / e.input;
        eprintln!(
            "{integrator:?}: largest |residual| {:.3} %; at the end kinetic {:.2} %, elastic {:.2} %, viscous {:.2} %, \
             artificial stress {:.2} %, stress work {:.2} % of the initial kinetic energy",
            100.0 * run.max_abs_energy_residual(),
            share(e.kinetic),
            share(e.elastic),
            share(e.viscous),
            share(e.artificial_stress),
            share(e.stress_work)
        );
        assert_eq!(e.plastic, 0.0, "the rings must stay elastic");
        assert_eq!((e.contact_stored, e.contact_dissipated), (0.0, 0.0), "there are no walls");
        assert!(e.viscous > 0.01 * e.input, "the viscosity must be at work");
        assert!(
            run.max_abs_energy_residual() < 0.01,
            "{integrator:?}: the energy balance misses {:.2} %",
            100.0 * run.max_abs_energy_residual()
        );
    }
}
