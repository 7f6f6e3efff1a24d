//! SPH verification: the shared radial return against closed forms, the elastic P-wave
//! speed, plane-strain compression between frictionless plates, the coarse ECAP stroke,
//! and thread-count independence.

use ecap_scene::wilkins_return::{Deviator, radial_return, von_mises};
use ecap_scene::{Material, Quiet, ResolutionName, SphSettings, Status, resolve_case};
use ecap_sph::{Body, Motion, Setup, Simulation, Wall, ecap};

/// The paper's copper alloy (mm, t, s, MPa), hardening modulus `h` MPa.
fn copper(h: f64) -> Material {
    Material {
        density: 8.96e-9,
        youngs_modulus: 124_000.0,
        poisson_ratio: 0.33,
        yield_stress: 400.0,
        hardening_modulus: h,
    }
}

fn settings(dx: f64) -> SphSettings {
    SphSettings { spacing_mm: dx, ..SphSettings::default() }
}

/// A fixed flat wall through `point` with outward normal `normal`.
fn plate(point: [f64; 2], normal: [f64; 2]) -> Wall {
    Wall::Plate { point, normal, motion: Motion::FIXED }
}

// ---------------------------------------------------------------------------------------
// Radial return (the shared `ecap_scene::wilkins_return`).

/// Drives the return along a proportional deviatoric strain path `e = t * dir` (strain
/// components `[xx, yy, zz, xy]`, tensor shear) in `n` increments and checks, at every
/// increment, the closed form of monotonic proportional loading:
/// `sigma_vm = 3G eps_eq` while elastic, then `sigma_vm = sigma_y0 + H eps_p` with
/// `eps_p = (3G eps_eq - sigma_y0)/(3G + H)`, `eps_eq = sqrt(2/3 e:e)`; and that the
/// deviator stays parallel to the strain direction.
fn check_proportional_path(dir: Deviator, h: f64) {
    let m = copper(h);
    let g = m.shear_modulus();
    let eq_dir =
        (2.0 / 3.0 * (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2] + 2.0 * dir[3] * dir[3])).sqrt();
    let n = 400;
    // Up to 10x the yield strain.
    let t_max = 10.0 * m.yield_stress / (3.0 * g) / eq_dir;
    let dt = t_max / n as f64;
    let (mut s, mut eps_p) = ([0.0; 4], 0.0);
    let mut yielded = false;
    for k in 1..=n {
        let trial: Deviator = std::array::from_fn(|i| s[i] + 2.0 * g * dir[i] * dt);
        let r = radial_return(trial, m.yield_stress_at(eps_p), g, h);
        s = r.deviator;
        eps_p += r.d_eps_p;
        yielded |= r.yielded();
        let eps_eq = eq_dir * dt * k as f64;
        let (vm_exact, ep_exact) = if 3.0 * g * eps_eq <= m.yield_stress {
            (3.0 * g * eps_eq, 0.0)
        } else {
            let ep = (3.0 * g * eps_eq - m.yield_stress) / (3.0 * g + h);
            (m.yield_stress + h * ep, ep)
        };
        let vm = von_mises(&s);
        assert!((vm - vm_exact).abs() <= 1e-10 * vm_exact, "k={k}: vm {vm} vs {vm_exact}");
        assert!((eps_p - ep_exact).abs() <= 1e-10 * ep_exact.max(1e-3), "k={k}: eps_p {eps_p} vs {ep_exact}");
        // Radial: S parallel to the strain direction.
        let scale =
            s.iter().zip(&dir).map(|(a, b)| a * b).sum::<f64>() / dir.iter().map(|b| b * b).sum::<f64>();
        for i in 0..4 {
            assert!((s[i] - scale * dir[i]).abs() <= 1e-10 * vm_exact, "k={k}: not radial {s:?}");
        }
    }
    assert!(yielded, "the path must pass the yield point");
}

#[test]
fn radial_return_uniaxial_perfectly_plastic() {
    // Deviatoric strain of uniaxial stress along x (all four components, S_zz carried).
    check_proportional_path([1.0, -0.5, -0.5, 0.0], 0.0);
}

#[test]
fn radial_return_uniaxial_hardening() {
    check_proportional_path([1.0, -0.5, -0.5, 0.0], 1860.0);
}

#[test]
fn radial_return_pure_shear_perfectly_plastic() {
    check_proportional_path([0.0, 0.0, 0.0, 1.0], 0.0);
}

#[test]
fn radial_return_pure_shear_hardening() {
    check_proportional_path([0.0, 0.0, 0.0, 1.0], 1860.0);
}

/// Yield in plane-strain pure shear happens at tau = sigma_y0/sqrt3 and in uniaxial
/// deviatoric loading at |s_xx - s_yy| = sigma_y0 only when S_zz is counted.
#[test]
fn radial_return_yield_points_count_s_zz() {
    let m = copper(0.0);
    let g = m.shear_modulus();
    let tau = m.yield_stress / 3f64.sqrt();
    let r = radial_return([0.0, 0.0, 0.0, 1.5 * tau], m.yield_stress, g, 0.0);
    assert!((r.deviator[3] - tau).abs() < 1e-10 * tau);
    // Plane-strain compression deviator (S_zz = 0): s_xx = -s_yy = sigma_y0/sqrt3 at yield.
    let k = m.yield_stress / 3f64.sqrt();
    let r = radial_return([2.0 * k, -2.0 * k, 0.0, 0.0], m.yield_stress, g, 0.0);
    assert!((r.deviator[0] - k).abs() < 1e-10 * k && r.deviator[2].abs() < 1e-12);
    // Dropping S_zz would misjudge the state [k, 0, -k, 0] (only s_xx and s_yy seen).
    let vm_full = von_mises(&[k, 0.0, -k, 0.0]);
    assert!((vm_full - m.yield_stress).abs() < 1e-10 * m.yield_stress);
}

// ---------------------------------------------------------------------------------------
// Elastic plane-strain P-wave.

/// A strip 40 x 4 mm between frictionless plates (so eps_yy = 0) is struck at its left end
/// by a plate at 1 m/s. The half-amplitude velocity front passes probes at 10 and 30 mm;
/// the speed between them is the plane-strain P-wave speed sqrt((K + 4G/3)/rho) within 3 %.
#[test]
fn sph_elastic_p_wave_speed() {
    p_wave_speed(ecap_scene::Integrator::PredictorCorrector);
}

/// Issue 13: the P-wave speed of [`sph_elastic_p_wave_speed`] under the Störmer–Verlet
/// integrator, within the same 3 %.
#[test]
fn issue13_verlet_elastic_p_wave_speed() {
    p_wave_speed(ecap_scene::Integrator::Verlet);
}

/// The P-wave test of [`sph_elastic_p_wave_speed`] under `integrator`.
fn p_wave_speed(integrator: ecap_scene::Integrator) {
    let m = copper(0.0);
    let (length, width, dx) = (40.0, 4.0, 0.25);
    let v0 = 1000.0;
    let drive =
        Wall::Plate { point: [0.0, 0.0], normal: [-1.0, 0.0], motion: Motion { speed: v0, ramp_time: 2e-7 } };
    let setup = Setup {
        material: m,
        settings: SphSettings { integrator, ..settings(dx) },
        body: Body::rectangle([0.0, 0.0], length, width, dx).particles(),
        walls: vec![plate([0.0, 0.0], [0.0, -1.0]), plate([0.0, width], [0.0, 1.0]), drive],
        friction: Vec::new(),
    };
    let mut sim = Simulation::new(setup).unwrap();
    // Probe columns: interior rows only (away from the plates' kernel truncation).
    let probes = [10.0, 30.0];
    let columns: Vec<Vec<usize>> = probes
        .iter()
        .map(|&px| {
            (0..sim.len())
                .filter(|&a| {
                    let r = sim.reference()[a];
                    // The two columns either side of the probe, interior rows.
                    (r[0] - px).abs() <= 0.5 * dx + 1e-9 && r[1] > 1.0 && r[1] < width - 1.0
                })
                .collect()
        })
        .collect();
    let mean_vx = |sim: &Simulation, c: &[usize]| {
        c.iter().map(|&a| sim.velocities()[a][0]).sum::<f64>() / c.len() as f64
    };
    let c = m.wave_speed();
    let mut arrival = [None; 2];
    let mut prev = (0.0, [0.0; 2]);
    while sim.time() < 38.0 / c {
        sim.step(f64::INFINITY).unwrap();
        for k in 0..2 {
            let u = mean_vx(&sim, &columns[k]);
            if arrival[k].is_none() && u >= 0.5 * v0 {
                // Linear interpolation of the crossing within the step.
                let f = (0.5 * v0 - prev.1[k]) / (u - prev.1[k]);
                arrival[k] = Some(prev.0 + f * (sim.time() - prev.0));
            }
            prev.1[k] = u;
        }

        prev.0 = sim.time();
    }
    let (t1, t2) = (arrival[0].expect("front at 10 mm"), arrival[1].expect("front at 30 mm"));
    let measured = (probes[1] - probes[0]) / (t2 - t1);
    let err = measured / c - 1.0;
    eprintln!(
        "P-wave ({integrator:?}): measured {measured:.4e} mm/s, sqrt((K+4G/3)/rho) = {c:.4e} mm/s, error {:.2} %",
        100.0 * err
    );
    assert!(err.abs() < 0.03, "P-wave speed {measured:.4e} vs {c:.4e} mm/s ({:.2} %)", 100.0 * err);
}

// ---------------------------------------------------------------------------------------
// Plane-strain compression between frictionless rigid plates.

/// Block side and particle spacing of the compression tests, mm.
const COMPRESSION_SIZE: f64 = 4.0;
const COMPRESSION_DX: f64 = 0.1;

struct Compression {
    /// (compression h/h0, mean axial stress from the top-plate force, MPa)
    samples: Vec<(f64, f64)>,
    /// Relative difference between the top and bottom plate forces at the end.
    plate_mismatch: f64,
    /// Relative difference between the top-plate force and -sigma_yy integrated over the
    /// middle section at the end.
    section_mismatch: f64,
}

/// A 4 x 4 mm block (dx 0.1 mm, 1600 particles) on a fixed plate, pressed by a plate at
/// 5 m/s (ramped over 0.05 mm; the elastic wave crosses the block ~200 times per 1 %
/// strain, so the test is quasi-static) to the height ratios `ratios`. The mean axial
/// stress is the top-plate force over the current width (area over gap); forces are
/// averaged over the last 0.02 mm of travel.
fn compress(h: f64, ratios: &[f64]) -> Compression {
    let m = copper(h);
    let (size, dx, speed) = (COMPRESSION_SIZE, COMPRESSION_DX, 5000.0);
    let motion = Motion { speed, ramp_time: 2.0 * 0.05 / speed };
    let top = Wall::Plate { point: [0.0, size], normal: [0.0, 1.0], motion };
    let setup = Setup {
        material: m,
        settings: settings(dx),
        body: Body::rectangle([0.0, 0.0], size, size, dx).particles(),
        walls: vec![plate([0.0, 0.0], [0.0, -1.0]), top],
        friction: Vec::new(),
    };
    let mut sim = Simulation::new(setup).unwrap();
    // Steps to the time the top plate has travelled `travel`; returns the time integral
    // of the bottom plate's force over the steps taken.
    let advance = |sim: &mut Simulation, travel: f64| {
        let t = motion.time_at(travel);
        let mut impulse = 0.0;
        while sim.time() < t * (1.0 - 1e-12) {
            let t0 = sim.time();
            sim.step(t - t0).unwrap();
            impulse += sim.wall_force(0) * (sim.time() - t0);
        }
        impulse
    };
    let mut samples = Vec::new();
    let window = 0.02;
    let (mut f_top, mut f_bottom) = (0.0, 0.0);
    for travel in ratios.iter().map(|r| (1.0 - r) * size) {
        advance(&mut sim, travel - window);
        let (w0, t0) = (sim.wall_work(1), sim.time());
        let impulse = advance(&mut sim, travel);
        // Mean forces over the window: top from its work over its travel, bottom (fixed)
        // from its impulse over the time.
        f_top = (sim.wall_work(1) - w0) / window;
        f_bottom = impulse / (sim.time() - t0);
        let gap = size - travel;
        let area: f64 = (0..sim.len()).map(|a| sim.volume(a)).sum();
        samples.push((gap / size, f_top / (area / gap)));
    }
    // -sigma_yy integrated over a mid-height slab of reference rows j0+1 ..= j1: the sum
    // of -sigma_yy V over the slab divided by its current thickness (the mean height of
    // row j1 minus that of row j0) is the force carried by a horizontal section.
    let ny = (size / dx).round() as usize;
    let (j0, j1) = (ny / 2 - 3, ny / 2 + 2);
    let row_of = |a: usize| ((sim.reference()[a][1] / dx) as usize).min(ny - 1);
    let mean_y = |j: usize| {
        let ys: Vec<f64> =
            (0..sim.len()).filter(|&a| row_of(a) == j).map(|a| sim.positions()[a][1]).collect();
        ys.iter().sum::<f64>() / ys.len() as f64
    };
    let slab: f64 = (0..sim.len())
        .filter(|&a| row_of(a) > j0 && row_of(a) <= j1)
        .map(|a| -sim.stress(a)[1] * sim.volume(a))
        .sum();
    let section = slab / (mean_y(j1) - mean_y(j0));
    Compression {
        samples,
        plate_mismatch: (f_bottom - f_top).abs() / f_top,
        section_mismatch: (section - f_top).abs() / f_top,
    }
}

#[test]
fn sph_plane_strain_compression_perfectly_plastic() {
    let run = compress(0.0, &[0.97, 0.95, 0.925, 0.9]);
    let plateau = 2.0 / 3f64.sqrt() * 400.0;
    for &(ratio, stress) in &run.samples {
        let err = stress / plateau - 1.0;
        eprintln!(
            "h/h0 {ratio:.3}: mean axial stress {stress:.1} MPa, (2/sqrt3) sigma_y0 = {plateau:.1}, {:.2} %",
            100.0 * err
        );
        assert!(err.abs() < 0.03, "h/h0 {ratio}: {stress:.1} MPa vs plateau {plateau:.1} MPa");
    }
    eprintln!(
        "plate mismatch {:.3} %, section mismatch {:.3} %",
        100.0 * run.plate_mismatch,
        100.0 * run.section_mismatch
    );
    assert!(
        run.plate_mismatch < 0.02,
        "top and bottom plate forces differ by {:.2} %",
        100.0 * run.plate_mismatch
    );
    assert!(
        run.section_mismatch < 0.02,
        "plate force vs section stress: {:.2} %",
        100.0 * run.section_mismatch
    );
}

#[test]
fn sph_plane_strain_compression_hardening() {
    let h = 1860.0;
    let m = copper(h);
    let g = m.shear_modulus();
    let run = compress(h, &[0.95, 0.9, 0.85, 0.8]);
    // sigma_vm = (sigma_y0 + H eps_eq)/(1 + H/3G), eps_eq = (2/sqrt3) ln(h0/h).
    let expected = |ratio: f64| {
        let eps_eq = 2.0 / 3f64.sqrt() * (1.0 / ratio).ln();
        2.0 / 3f64.sqrt() * (m.yield_stress + h * eps_eq) / (1.0 + h / (3.0 * g))
    };
    for &(ratio, stress) in &run.samples {
        let want = expected(ratio);
        let err = stress / want - 1.0;
        eprintln!(
            "h/h0 {ratio:.3}: mean axial stress {stress:.1} MPa, expected {want:.1}, {:.2} %",
            100.0 * err
        );
        assert!(err.abs() < 0.03, "h/h0 {ratio}: {stress:.1} MPa vs {want:.1} MPa");
    }
    let (a, b) = (run.samples[0], run.samples[run.samples.len() - 1]);
    let slope = (b.1 - a.1) / (expected(b.0) - expected(a.0));
    eprintln!("hardening slope ratio {slope:.3}");
    assert!((slope - 1.0).abs() < 0.1, "hardening slope off by {:.1} %", 100.0 * (slope - 1.0));
    assert!(
        run.section_mismatch < 0.02,
        "plate force vs section stress: {:.2} %",
        100.0 * run.section_mismatch
    );
}

// ---------------------------------------------------------------------------------------
// ECAP.

/// Spacing of the speed-insensitivity check, mm (780 particles: a quarter of the coarse
/// case's cost per run).
const ECAP_TEST_SPACING_MM: f64 = 1.0;

/// Spacing of the short thread-count comparison, mm.
const THREADS_TEST_SPACING_MM: f64 = 1.0;

/// A quarter of the case's piston speed, for the speed-insensitivity check, mm/s.
const SLOW_SPEED_MM_S: f64 = 2500.0;

/// The psi = 45° bundled case presses its full stroke at spacing `dx` and piston speed
/// `speed` (mm/s): completed, no particle centre outside the die at any frame, and the
/// leading face has left the entry channel. Returns the max kinetic/plastic-work ratio and
/// the mean force (N/mm).
fn ecap_full_stroke(dx: f64, speed: f64) -> (f64, f64) {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let mut settings = case.sph_settings(ResolutionName::Coarse);
    settings.spacing_mm = dx;
    let mut scene = case.scene.clone();
    scene.piston_speed = speed;
    let res = ecap_sph::run(&scene, &settings, &case.file.name, &Quiet).unwrap();
    assert_eq!(res.status, Status::Completed, "{}", res.reason);
    assert!((res.stroke_reached_mm - scene.stroke).abs() < 1e-9);
    assert_eq!(res.frames.len(), scene.frames.len());
    for f in &res.frames {
        let worst =
            f.points.position.iter().map(|p| scene.die.distance(*p)).fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst <= 0.0,
            "stroke {:.2} mm: a particle centre is {worst:.4} mm outside the die",
            f.stroke_mm
        );
    }
    let summary = res.summary();
    let ratio = summary.max_kinetic_over_plastic_work.unwrap();
    let last = res.history.last().unwrap();
    eprintln!(
        "ECAP psi45 dx {dx} mm, {speed} mm/s: {} steps, {:.1} s, max KE/Wp {ratio:.4}, mean force {:.0} N/mm, \
         plastic work {:.4e}, piston work {:.4e} N mm/mm",
        res.cost.steps,
        res.cost.wall_s,
        summary.mean_force_n_per_mm.unwrap_or(f64::NAN),
        last.plastic_work,
        last.external_work
    );
    // The leading face is in the exit channel (x > 0) at the end of the stroke.
    let end = res.final_frame().unwrap();
    for &i in &res.surfaces.leading_face {
        assert!(
            end.points.position[i as usize][0] > 0.0,
            "leading-face particle {i} still in the entry channel"
        );
    }
    (ratio, summary.mean_force_n_per_mm.unwrap())
}

/// The coarse case's full stroke (0.625 mm, the case's piston speed) stays inside the die
/// and is quasi-static: kinetic energy under 2 % of the plastic work over the second half of
/// the stroke.
#[test]
fn sph_ecap_psi45_full_stroke() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let dx = case.sph_settings(ResolutionName::Coarse).spacing_mm;
    let (ratio, _) = ecap_full_stroke(dx, case.scene.piston_speed);
    assert!(ratio < 0.02, "kinetic/plastic work {ratio:.4} >= 2 %");
}

/// Quasi-static in the sense that matters: a quarter of the piston speed changes the mean
/// force by less than 5 % (measured 3.6 % at 1.0 mm).
#[test]
#[ignore = "about 2 minutes on two idle cores (5x the steps of the case speed test)"]
fn sph_ecap_force_insensitive_to_piston_speed() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let (_, fast) = ecap_full_stroke(ECAP_TEST_SPACING_MM, case.scene.piston_speed);
    let (ratio, slow) = ecap_full_stroke(ECAP_TEST_SPACING_MM, SLOW_SPEED_MM_S);
    assert!(ratio < 0.02, "kinetic/plastic work {ratio:.4} >= 2 %");
    assert!(
        ((fast - slow) / slow).abs() < 0.05,
        "mean force {fast:.0} at the case speed, {slow:.0} at a quarter"
    );
}

/// Results do not depend on the thread count: a short ECAP run (1 mm spacing, 2 mm of
/// stroke) on 1 and 2 threads is bitwise identical, and so is the run called from outside
/// any pool (as the binary calls it: the run loop then moves onto a global-pool worker).
#[test]
fn sph_results_independent_of_thread_count() {
    results_independent_of_thread_count(ecap_scene::Integrator::PredictorCorrector);
}

/// Issue 13: the thread-count test of [`sph_results_independent_of_thread_count`] under the
/// Störmer–Verlet integrator (its two symmetric passes and the kept kernel values).
#[test]
fn issue13_verlet_results_independent_of_thread_count() {
    results_independent_of_thread_count(ecap_scene::Integrator::Verlet);
}

/// The thread-count test under `integrator`.
fn results_independent_of_thread_count(integrator: ecap_scene::Integrator) {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let mut settings = case.sph_settings(ResolutionName::Coarse);
    settings.spacing_mm = THREADS_TEST_SPACING_MM;
    settings.integrator = integrator;
    let mut scene = case.scene.clone();
    scene.stroke = 2.0;
    scene.frames = vec![0.5, 1.0];
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| ecap_sph::run(&scene, &settings, "threads", &Quiet).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert!(rayon::current_thread_index().is_none(), "the test thread is not a pool worker");
    let outside = ecap_sph::run(&scene, &settings, "threads", &Quiet).unwrap();
    assert_eq!(one.frames, outside.frames, "frames differ when run from outside a pool");
    assert_eq!(one.history, outside.history, "histories differ when run from outside a pool");
    assert_eq!((one.cost.threads, two.cost.threads), (1, 2));
    assert_eq!(one.status, Status::Completed, "{}", one.reason);
    assert_eq!(one.frames, two.frames, "frames differ between 1 and 2 threads");
    assert_eq!(one.history, two.history, "histories differ between 1 and 2 threads");
    assert!(
        one.frames.last().unwrap().points.eps_p.iter().any(|&e| e > 0.0),
        "the run must reach plasticity"
    );
}

/// Failure is a result: without artificial viscosity, with a CFL number far above the
/// stability limit, the run stops with status failed, a reason, the stroke reached and a
/// frame of the last state.
#[test]
fn sph_unstable_run_fails_cleanly() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let mut settings = case.sph_settings(ResolutionName::Coarse);
    settings.spacing_mm = THREADS_TEST_SPACING_MM;
    settings.cfl = 1.0;
    settings.viscosity_alpha = 0.0;
    settings.viscosity_beta = 0.0;
    settings.smoothing_ratio = 1.0;
    let res = ecap_sph::run(&case.scene, &settings, "unstable", &Quiet).unwrap();
    assert_eq!(res.status, Status::Failed);
    assert!(!res.reason.is_empty());
    assert!(res.stroke_reached_mm < case.scene.stroke);
    let last = res.final_frame().expect("a frame of the last state");
    assert!((last.stroke_mm - res.stroke_reached_mm).abs() < 1e-12);
    eprintln!("unstable run: {} at {:.3} mm", res.reason, res.stroke_reached_mm);
}

/// The ECAP piston starts on the billet and moves as the scene prescribes.
#[test]
fn sph_piston_motion_matches_scene() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let s = &case.scene;
    let setup = ecap::setup(s, &case.sph_settings(ResolutionName::Coarse));
    let Wall::Plate { point, motion, .. } = &setup.walls[ecap::PISTON] else { panic!("piston is a plate") };
    assert_eq!(point[1], s.piston_start());
    assert_eq!(*motion, s.piston_motion());
}

/// Total energy (kinetic plus elastic, `sum V (p²/2K + S:S/4G)`) over its initial value,
/// after every step, and the largest linear momentum (over `M v0`) of a free elastic
/// block set in a breathing (pure-shear) oscillation, no walls, default numerics, over
/// `steps` steps of `integrator`.
fn free_oscillation(integrator: ecap_scene::Integrator, steps: usize) -> (Vec<f64>, f64) {
    free_oscillation_with(SphSettings { integrator, ..settings(0.2) }, steps)
}

/// [`free_oscillation`] with the numerics `s` (spacing 0.2 mm).
fn free_oscillation_with(s: SphSettings, steps: usize) -> (Vec<f64>, f64) {
    let m = copper(0.0);
    let (size, dx, v0) = (4.0, s.spacing_mm, 1000.0);
    let setup = Setup {
        material: m,
        settings: s.clone(),
        body: Body::rectangle([0.0, 0.0], size, size, dx).particles(),
        walls: vec![],
        friction: Vec::new(),
    };
    let mut sim = Simulation::new(setup).unwrap();
    let c = 0.5 * size;
    // Isochoric, irrotational: v = v0 (x - c, -(y - c)) / (L/2).
    sim.set_velocity(|x| [v0 * (x[0] - c) / c, -v0 * (x[1] - c) / c]);
    let (k_mod, g) = (m.bulk_modulus(), m.shear_modulus());
    let energy = |sim: &Simulation| {
        let elastic: f64 = (0..sim.len())
            .map(|a| {
                let (p, st) = (sim.pressure(a), sim.stress(a));
                let dev = [st[0] + p, st[1] + p, st[2] + p, st[3]];
                let ss = dev[0] * dev[0] + dev[1] * dev[1] + dev[2] * dev[2] + 2.0 * dev[3] * dev[3];
                sim.volume(a) * (p * p / (2.0 * k_mod) + ss / (4.0 * g))
            })
            .sum();
        sim.kinetic_energy() + elastic
    };
    let e0 = energy(&sim);
    let p_scale = sim.masses().iter().sum::<f64>() * v0;
    let mut history = Vec::with_capacity(steps);
    let mut dp = 0.0f64;
    for _ in 0..steps {
        if let Err(f) = sim.step(f64::INFINITY) {
            eprintln!("{:?} stopped after {} steps: {}", s.integrator, history.len(), f.reason);
            break;
        }
        history.push(energy(&sim) / e0);
        let mut p = [0.0; 2];
        for (mi, vi) in sim.masses().iter().zip(sim.velocities()) {
            p[0] += mi * vi[0];
            p[1] += mi * vi[1];
        }
        dp = dp.max(p[0].hypot(p[1]) / p_scale);
    }
    assert!(sim.plastic_strain().iter().all(|&e| e == 0.0), "the oscillation must stay elastic");
    (history, dp)
}

/// Issue 13: the kick–drift–kick integrator (one rate evaluation per step) follows the
/// predictor–corrector's energy history of a viscously damped free elastic oscillation
/// (about 8 periods, 900 steps; the viscosity takes 80 % of the energy) to 0.5 % of the
/// initial energy at every step (both are second order in dt), creates no more energy
/// than it (the early peak is the SPH sums' departure from the continuum elastic energy),
/// and conserves linear momentum to round-off (the pair forces are antisymmetric).
#[test]
fn issue13_kick_drift_kick_matches_predictor_corrector_energy() {
    use ecap_scene::Integrator;
    let steps = 900;
    let (kdk, dp) = free_oscillation(Integrator::KickDriftKick, steps);
    let (pc, _) = free_oscillation(Integrator::PredictorCorrector, steps);
    let worst = kdk.iter().zip(&pc).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let peak = kdk.iter().cloned().fold(0.0, f64::max);
    let peak_pc = pc.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "energy after {steps} steps: kick-drift-kick {:.4}, predictor-corrector {:.4} of E0; largest gap {worst:.2e}, peaks {peak:.5}, {peak_pc:.5}, momentum {dp:.1e}",
        kdk[steps - 1],
        pc[steps - 1]
    );
    assert!(kdk[steps - 1] < 0.5, "the viscosity must take a good part of the energy");
    assert!(worst < 5e-3, "energy histories differ by {worst:.2e} of E0");
    assert!(peak <= peak_pc + 1e-3, "kick-drift-kick creates energy: peak {peak:.5} vs {peak_pc:.5} E0");
    assert!(dp < 1e-12, "kick-drift-kick momentum drift {dp:.1e}");
}

/// Issue 13: the Störmer–Verlet integrator follows the predictor–corrector's energy
/// history of the damped free oscillation of
/// [`issue13_kick_drift_kick_matches_predictor_corrector_energy`] to 0.5 % of the initial
/// energy at every step, creates no more energy than it, and conserves linear momentum to
/// round-off.
#[test]
fn issue13_verlet_matches_predictor_corrector_energy() {
    use ecap_scene::Integrator;
    let steps = 900;
    let (sv, dp) = free_oscillation(Integrator::Verlet, steps);
    let (pc, _) = free_oscillation(Integrator::PredictorCorrector, steps);
    assert_eq!(sv.len(), steps, "the Störmer–Verlet run stopped");
    let worst = sv.iter().zip(&pc).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let peak = sv.iter().cloned().fold(0.0, f64::max);
    let peak_pc = pc.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "energy after {steps} steps: Störmer-Verlet {:.4}, predictor-corrector {:.4} of E0; largest gap {worst:.2e}, peaks {peak:.5}, {peak_pc:.5}, momentum {dp:.1e}",
        sv[steps - 1],
        pc[steps - 1]
    );
    assert!(sv[steps - 1] < 0.5, "the viscosity must take a good part of the energy");
    assert!(worst < 5e-3, "energy histories differ by {worst:.2e} of E0");
    assert!(peak <= peak_pc + 1e-3, "Störmer-Verlet creates energy: peak {peak:.5} vs {peak_pc:.5} E0");
    assert!(dp < 1e-12, "Störmer-Verlet momentum drift {dp:.1e}");
}

/// Issue 13, linear stability: with the artificial viscosity and stress off, nothing damps
/// the free elastic oscillation of [`free_oscillation`]. The symplectic Störmer–Verlet
/// keeps the total energy within 2 % of its initial value over 3000 steps (about 25 periods
/// of the breathing mode) at CFL 0.5 and still at 0.9 (measured: within 0.2 % and 0.6 %);
/// the schemes that amplify every mode (Heun by `(1 + (w dt)^4/4)^(1/2)` per step, the
/// kick–drift–kick faster) at CFL 0.5 more than double it (measured: both blow up, within
/// 77 and 18 steps).
#[test]
fn issue13_verlet_does_not_amplify_undamped_waves() {
    use ecap_scene::Integrator;
    let steps = 3000;
    let undamped = |integrator, cfl| {
        let s = SphSettings {
            integrator,
            cfl,
            viscosity_alpha: 0.0,
            viscosity_beta: 0.0,
            artificial_stress: 0.0,
            ..settings(0.2)
        };
        let (e, _) = free_oscillation_with(s, steps);
        let (lo, hi) = e.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        eprintln!(
            "{integrator:?} at CFL {cfl}: {} steps, energy in [{lo:.5}, {hi:.5}] E0, last {:.5}",
            e.len(),
            e.last().unwrap_or(&f64::NAN)
        );
        (e.len(), lo, hi)
    };
    for cfl in [0.5, 0.9] {
        let (n, lo, hi) = undamped(Integrator::Verlet, cfl);
        assert_eq!(n, steps, "Störmer–Verlet at CFL {cfl} stopped");
        assert!(lo > 0.98 && hi < 1.02, "Störmer–Verlet at CFL {cfl}: energy in [{lo:.4}, {hi:.4}] E0");
    }
    for integrator in [Integrator::KickDriftKick, Integrator::PredictorCorrector] {
        let (_, _, hi) = undamped(integrator, 0.5);
        assert!(hi > 2.0, "{integrator:?} at CFL 0.5 was expected to amplify: peak {hi:.4} E0");
    }
}

/// Issue 13: `sph.integrator` defaults to Störmer–Verlet, selects kick–drift–kick and the
/// predictor–corrector by name, and an unknown scheme is a case error, not a silent default.
#[test]
fn issue13_integrator_is_a_case_setting() {
    use ecap_scene::{Case, Integrator};
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/fagan2012-psi45.toml")).unwrap();
    let case = Case::parse(&text, "test").unwrap();
    assert_eq!(case.sph_settings(ResolutionName::Coarse).integrator, Integrator::Verlet);
    let pc = Case::parse(&format!("{text}\n[sph]\nintegrator = \"predictor_corrector\"\n"), "test").unwrap();
    assert_eq!(pc.sph_settings(ResolutionName::Coarse).integrator, Integrator::PredictorCorrector);
    let kdk = Case::parse(&format!("{text}\n[sph]\nintegrator = \"kick_drift_kick\"\n"), "test").unwrap();
    assert_eq!(kdk.sph_settings(ResolutionName::Coarse).integrator, Integrator::KickDriftKick);
    let sv = Case::parse(&format!("{text}\n[sph]\nintegrator = \"verlet\"\n"), "test").unwrap();
    assert_eq!(sv.sph_settings(ResolutionName::Coarse).integrator, Integrator::Verlet);
    assert!(Case::parse(&format!("{text}\n[sph]\nintegrator = \"leapfrog\"\n"), "test").is_err());
}

// ---------------------------------------------------------------------------------------
// Issue 13: the energy audit.

/// Every integrator.
const INTEGRATORS: [ecap_scene::Integrator; 3] = [
    ecap_scene::Integrator::PredictorCorrector,
    ecap_scene::Integrator::KickDriftKick,
    ecap_scene::Integrator::Verlet,
];

/// Issue 13: the energy account of the coarse psi = 45° case over its first 3 mm of stroke
/// (billet resting on the die, the piston ramp, the start of the corner's shear) closes:
/// under each integrator the piston work equals kinetic + elastic + plastic + viscous +
/// artificial-stress + contact terms within 1 % at every sample past 1 mm (measured at
/// 4 mm: 0.003–0.3 %). The artificial stress's share is reported, and it is no round-off:
/// the balance would miss it by more than the tolerance (measured: it puts in 5.7 % of the
/// piston work).
#[test]
fn issue13_energy_balance_closes_on_a_short_ecap_run() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    for integrator in INTEGRATORS {
        let mut settings = case.sph_settings(ResolutionName::Coarse);
        settings.integrator = integrator;
        let mut scene = case.scene.clone();
        scene.stroke = 3.0;
        scene.frames = vec![1.0];
        let res = ecap_sph::run(&scene, &settings, "audit", &Quiet).unwrap();
        assert_eq!(res.status, Status::Completed, "{integrator:?}: {}", res.reason);
        let mut worst = 0.0f64;
        for s in res.history.iter().filter(|s| s.stroke_mm >= 1.0) {
            let e = s.energy.expect("every SPH sample has the audit");
            assert_eq!((e.kinetic, e.plastic, e.input), (s.kinetic, s.plastic_work, s.external_work));
            worst = worst.max(e.residual().unwrap().abs());
        }
        let e = res.history.last().unwrap().energy.unwrap();
        let share = |v: f64| 100.0 * v / e.input;
        eprintln!(
            "{integrator:?}: largest |residual| {:.3} % past 1 mm; at 3 mm of {:.1} N mm/mm: kinetic {:.2} %, \
             elastic {:.2} %, plastic {:.2} %, viscous {:.2} %, artificial stress {:.2} %, contact stored \
             {:.3} %, dissipated {:.3} %; stress work {:.2} %",
            100.0 * worst,
            e.input,
            share(e.kinetic),
            share(e.elastic),
            share(e.plastic),
            share(e.viscous),
            share(e.artificial_stress),
            share(e.contact_stored),
            share(e.contact_dissipated),
            share(e.stress_work)
        );
        assert!(
            worst < 0.01,
            "{integrator:?}: the energy balance misses {:.2} % of the input",
            100.0 * worst
        );
        assert!(e.plastic > 0.0 && e.viscous > 0.0 && e.elastic > 0.0 && e.contact_stored > 0.0);
        assert!(e.contact_dissipated >= -1e-9 * e.input, "{integrator:?}: the contact created energy");
        assert!(
            e.artificial_stress.abs() > 0.01 * e.input,
            "{integrator:?}: artificial stress work negligible"
        );
        let audit = res.summary().energy.expect("the summary carries the audit");
        assert_eq!(audit.terms, e);
        assert_eq!(audit.artificial_stress_fraction, Some(e.artificial_stress / e.input));
    }
}

/// Issue 13, the elastic term against the closed form: a 4 x 4 mm copper block (dx 0.2 mm)
/// confined by four frictionless plates, the top one pressing at 50 mm/s (ramped over
/// 20 µs, about 20 elastic wave crossings, so the state stays homogeneous) to 0.1 %
/// strain, elastic throughout. In the interior (the particles farther than the kernel
/// support from every surface) the elastic energy per reference volume matches the
/// linear-elastic `K eps_v²/2 + G e:e` (plane strain) of the interior's measured strain
/// (`eps_xx`, `eps_yy` from the mean positions of its rows and columns) within 1 %
/// under each integrator; the audit's elastic term is the sum of the particles' energies,
/// and the energy balance closes within 1 % (the contact springs hold about a tenth of it).
#[test]
fn issue13_elastic_energy_of_confined_compression() {
    let m = copper(0.0);
    let (size, dx, speed, travel): (f64, f64, f64, f64) = (4.0, 0.2, 50.0, 0.004);
    let motion = Motion { speed, ramp_time: 2e-5 };
    let n = (size / dx).round() as usize;
    // Rows and columns 0..=3 are within the support (2.6 dx) of a surface row; hi - lo odd.
    let (lo, hi) = (4, n - 5);
    assert_eq!((hi - lo) % 2, 1);
    for integrator in INTEGRATORS {
        let walls = vec![
            plate([0.0, 0.0], [0.0, -1.0]),
            plate([0.0, 0.0], [-1.0, 0.0]),
            plate([size, 0.0], [1.0, 0.0]),
            Wall::Plate { point: [0.0, size], normal: [0.0, 1.0], motion },
        ];
        let setup = Setup {
            material: m,
            settings: SphSettings { integrator, ..settings(dx) },
            body: Body::rectangle([0.0, 0.0], size, size, dx).particles(),
            walls,
            friction: Vec::new(),
        };
        let mut sim = Simulation::new(setup).unwrap();
        let x0 = sim.positions().to_vec();
        let t_end = motion.time_at(travel);
        while sim.time() < t_end * (1.0 - 1e-12) {
            let t = sim.time();
            sim.step(t_end - t).unwrap();
        }
        assert!(sim.plastic_strain().iter().all(|&e| e == 0.0), "the block must stay elastic");
        let index = |a: usize, k: usize| (x0[a][k] / dx) as usize;
        let inside = |a: usize| (lo..=hi).contains(&index(a, 0)) && (lo..=hi).contains(&index(a, 1));
        // Mean coordinate `k` of the interior particles in reference row or column `i`.
        let mean_at = |x: &[[f64; 2]], k: usize, i: usize| {
            let sel: Vec<f64> =
                (0..x.len()).filter(|&a| inside(a) && index(a, k) == i).map(|a| x[a][k]).collect();
            sel.iter().sum::<f64>() / sel.len() as f64
        };
        // Over an even number of spacings (the mean of two spans): the rows settle in pairs
        // (alternate spacings differ by about 40 %, a mode the kernel sums do not see), which
        // an odd number of spacings would count once too often.
        let span = |k: usize, i: usize, j: usize| {
            let x = sim.positions();
            (mean_at(x, k, j) - mean_at(x, k, i)) / (mean_at(&x0, k, j) - mean_at(&x0, k, i)) - 1.0
        };
        let strain = |k: usize| 0.5 * (span(k, lo, hi - 1) + span(k, lo + 1, hi));
        let (exx, eyy) = (strain(0), strain(1));
        let (k_mod, g) = (m.bulk_modulus(), m.shear_modulus());
        let ev = exx + eyy;
        let ee = (exx - ev / 3.0).powi(2) + (eyy - ev / 3.0).powi(2) + (ev / 3.0).powi(2);
        let want = 0.5 * k_mod * ev * ev + g * ee;
        let interior: Vec<usize> = (0..sim.len()).filter(|&a| inside(a)).collect();
        let got =
            interior.iter().map(|&a| sim.elastic_energy(a)).sum::<f64>() / (interior.len() as f64 * dx * dx);
        let e = sim.energy();
        let total: f64 = (0..sim.len()).map(|a| sim.elastic_energy(a)).sum();
        eprintln!(
            "{integrator:?}: interior eps_xx {exx:.3e}, eps_yy {eyy:.3e}; elastic energy density {got:.5e} vs \
             {want:.5e} MPa ({:+.3} %); whole block {:.4e}, contact springs {:.3e}, kinetic {:.2e} N mm/mm, \
             residual {:.3} %",
            100.0 * (got / want - 1.0),
            e.elastic,
            e.contact_stored,
            e.kinetic,
            100.0 * e.residual().unwrap()
        );
        assert!(eyy < -0.8e-3 && exx.abs() < 0.1 * eyy.abs(), "not a confined compression");
        assert!((got / want - 1.0).abs() < 0.01, "{integrator:?}: energy density {got:.5e} vs {want:.5e}");
        assert!(
            (e.elastic - total).abs() <= 1e-12 * total,
            "the audit's elastic term is not the particles' sum"
        );
        assert!(e.residual().unwrap().abs() < 0.01, "{integrator:?}: residual {:.3e}", e.residual().unwrap());
    }
}
