//! Issue 15, SPH half: Coulomb friction at the wall contact against known answers (the
//! block on an inclined plane by the equivalence principle), the energy audit closing with
//! friction on, and the frictionless path pinned bitwise to the code before friction.

use ecap_scene::{Integrator, Material, ResolutionName, SphSettings, resolve_case};
use ecap_sph::{Body, Motion, Setup, Simulation, Wall, ecap};

/// The integrators the tests run under.
const INTEGRATORS: [Integrator; 3] =
    [Integrator::PredictorCorrector, Integrator::KickDriftKick, Integrator::Verlet];

/// The paper's copper, elastic throughout (yield stress out of reach).
fn elastic_copper() -> Material {
    Material {
        density: 8.96e-9,
        youngs_modulus: 124_000.0,
        poisson_ratio: 0.33,
        yield_stress: 1e7,
        hardening_modulus: 0.0,
    }
}

/// Magnitude of the pseudo-gravity of the inclined-plane test, mm/s² (10^5 g: the block's
/// weight stresses it by rho g H = 9 MPa, elastic, and it slides a few tenths of a
/// millimetre in the 20 µs of the test).
const GRAVITY: f64 = 1e9;

/// A 2 x 1 mm elastic block (dx 0.1 mm, 200 particles) at rest on a frictional plate
/// (coefficient `mu`) that accelerates at `g cos(theta)` towards the block and slides along
/// its face at `g sin(theta)`, from rest: in the plate's frame (equivalence principle) the
/// block sits on a plane inclined at `theta` under gravity `g`. Returns the block's mean
/// acceleration along the plane relative to the plate (least squares over 5–20 µs, after
/// the block has settled on the suddenly loaded plate; positive up the slope), mm/s².
fn incline(integrator: Integrator, mu: f64, theta_deg: f64) -> f64 {
    let (w, h, dx) = (2.0, 1.0, 0.1);
    let theta = theta_deg.to_radians();
    let (a_n, a_t) = (GRAVITY * theta.cos(), GRAVITY * theta.sin());
    // Constant accelerations: a ramp far longer than the test.
    let ramp = 1.0;
    let plate = Wall::SlidingPlate {
        point: [0.0, 0.0],
        normal: [0.0, -1.0],
        motion: Motion { speed: a_n * ramp, ramp_time: ramp },
        tangent: [1.0, 0.0],
        slide: Motion { speed: a_t * ramp, ramp_time: ramp },
    };
    let setup = Setup {
        material: elastic_copper(),
        settings: SphSettings { spacing_mm: dx, integrator, ..SphSettings::default() },
        body: Body::rectangle([-0.5 * w, 0.0], w, h, dx).particles(),
        walls: vec![plate],
        friction: vec![mu],
    };
    let mut sim = Simulation::new(setup).unwrap();
    let total: f64 = sim.masses().iter().sum();
    let (t0, t1) = (5e-6, 20e-6);
    let (mut n, mut st, mut sv, mut stt, mut stv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    while sim.time() < t1 {
        sim.step(t1 - sim.time()).unwrap();
        let t = sim.time();
        if t < t0 {
            continue;
        }
        // The block's mean velocity along the plate minus the plate's surface velocity.
        let vx: f64 = sim.velocities().iter().zip(sim.masses()).map(|(v, m)| m * v[0]).sum::<f64>() / total;
        let rel = vx - a_t * t;
        (n, st, sv, stt, stv) = (n + 1.0, st + t, sv + rel, stt + t * t, stv + t * rel);
    }
    // The relative acceleration along the plate, the slope of the slip velocity in time;
    // up the slope is +x (the pseudo-gravity pulls along -x).
    (n * stv - st * sv) / (n * stt - st * st)
}

/// Issue 15: a block on an inclined plane with Coulomb friction mu = 0.5 sticks at
/// theta = 20° (tan theta = 0.36 < mu: relative acceleration under 1 % of g sin theta) and
/// slides at 40° and 60° (tan theta = 0.84, 1.73) down the slope with acceleration
/// `g (sin theta - mu cos theta)` within 3 %, under every integrator; frictionless it
/// slides at `g sin theta`. The plane is a plate accelerating at `g cos theta` towards the
/// block and sliding along its face at `g sin theta` (the equivalence principle), the
/// block elastic; the 3 % covers the normal force's ringing after the sudden loading
/// (the friction follows the instantaneous normal force).
#[test]
fn issue15_sph_block_on_inclined_plane_sticks_and_slides() {
    let mu = 0.5;
    for integrator in INTEGRATORS {
        for theta_deg in [20.0f64, 40.0, 60.0] {
            let th = theta_deg.to_radians();
            let got = incline(integrator, mu, theta_deg);
            let slide = GRAVITY * (th.sin() - mu * th.cos());
            eprintln!(
                "{integrator:?}, theta {theta_deg}°: relative acceleration {:.4} g (Coulomb: {:.4} g)",
                got / GRAVITY,
                -slide.max(0.0) / GRAVITY
            );
            if th.tan() < mu {
                assert!(
                    got.abs() < 0.01 * GRAVITY * th.sin(),
                    "{integrator:?}, theta {theta_deg}°: slips at {:.4} g, must stick",
                    got / GRAVITY
                );
            } else {
                assert!(
                    (-got / slide - 1.0).abs() < 0.03,
                    "{integrator:?}, theta {theta_deg}°: slides at {:.4} g, Coulomb {:.4} g",
                    -got / GRAVITY,
                    slide / GRAVITY
                );
            }
        }
    }
    // Frictionless, the block slides at g sin theta (the test sees the friction).
    let got = incline(Integrator::Verlet, 0.0, 20.0);
    let free = GRAVITY * 20f64.to_radians().sin();
    assert!(
        (-got / free - 1.0).abs() < 0.03,
        "frictionless: {:.4} g vs {:.4} g",
        -got / GRAVITY,
        free / GRAVITY
    );
}

/// Issue 15: with die and piston friction 0.1 the energy account of the coarse psi = 45°
/// case over its first 3 mm of stroke still closes within 1 % at every 0.25 mm past 1 mm,
/// under the predictor–corrector and the Störmer–Verlet integrators, and the friction's
/// dissipation (booked in `contact_dissipated`) is positive and no round-off: more than
/// the 1 % tolerance of the piston work.
#[test]
fn issue15_sph_energy_balance_closes_with_friction() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    for integrator in [Integrator::PredictorCorrector, Integrator::Verlet] {
        let mut settings = case.sph_settings(ResolutionName::Coarse);
        settings.integrator = integrator;
        let mut scene = case.scene.clone();
        scene.die_friction = 0.1;
        scene.piston_friction = 0.1;
        let mut sim = Simulation::new(ecap::setup(&scene, &settings)).unwrap();
        let t_end = scene.piston_motion().time_at(3.0);
        let (mut next, mut worst) = (1.0, 0.0f64);
        while sim.time() < t_end {
            sim.step(t_end - sim.time()).unwrap();
            if sim.wall_travel(ecap::PISTON) >= next {
                next += 0.25;
                worst = worst.max(sim.energy().residual().unwrap().abs());
            }
        }
        let e = sim.energy();
        worst = worst.max(e.residual().unwrap().abs());
        let friction = sim.friction_dissipated();
        eprintln!(
            "{integrator:?}: largest |residual| {:.3} % past 1 mm; at 3 mm of {:.1} N mm/mm: friction {:.2} %, \
             contact dissipated {:.2} %, plastic {:.2} %, kinetic {:.2} %",
            100.0 * worst,
            e.input,
            100.0 * friction / e.input,
            100.0 * e.contact_dissipated / e.input,
            100.0 * e.plastic / e.input,
            100.0 * e.kinetic / e.input
        );
        assert!(worst < 0.01, "{integrator:?}: the balance misses {:.2} % of the input", 100.0 * worst);
        assert!(friction > 0.01 * e.input, "{integrator:?}: friction dissipated {friction:.3e} only");
        assert!(e.contact_dissipated >= friction, "{integrator:?}: friction not in contact_dissipated");
    }
}

/// The short psi = 45° run of the frictionless bitwise check: the case at the coarse
/// resolution, stroke 4 mm (frames at the case's fractions), under `integrator`.
fn short_psi45(integrator: Integrator) -> ecap_scene::RunResult {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let mut settings = case.sph_settings(ResolutionName::Coarse);
    settings.integrator = integrator;
    let mut scene = case.scene.clone();
    scene.stroke = 4.0;
    assert_eq!((scene.die_friction, scene.piston_friction), (0.0, 0.0), "the paper's case is frictionless");
    ecap_sph::run(&scene, &settings, "short", &ecap_scene::Quiet).unwrap()
}

/// Issue 15: mu = 0 is bitwise the code before friction. The values are those of the
/// `ecap-bench run` of this scene (`fagan2012-psi45` with `stroke_mm = 4.0`, coarse, one
/// thread) built from main at 58edb27, before friction existed: the sums in particle order
/// of the final frame's positions, velocities and plastic strains, the last history
/// sample's force and piston work and the contact's dissipation, compared bit for bit.
/// What this pins: the frictionless path of the friction code (every term skipped) and
/// all the SPH around it; any later change to the SPH that moves a result by one bit must
/// set new values here (and say why), so it is also a regression pin of the solver.
#[test]
fn issue15_sph_frictionless_is_bitwise_the_code_before_friction() {
    let golden: [(Integrator, [f64; 6]); 2] = [
        (
            Integrator::PredictorCorrector,
            [
                27919.904597515775,
                -18876936.04600085,
                21.702119862531475,
                1415.0018546477218,
                3850.3021759540375,
                0.9648384280008333,
            ],
        ),
        (
            Integrator::Verlet,
            [
                27920.54592144122,
                -18963382.554221205,
                21.681579354344606,
                1414.5965106961373,
                3855.5957189633077,
                1.2046589635636558,
            ],
        ),
    ];
    for (integrator, want) in golden {
        let res = short_psi45(integrator);
        let f = &res.final_frame().unwrap().points;
        let sx = f.position.iter().fold(0.0, |s, p| s + p[0] + p[1]);
        let sv = f.velocity.iter().fold(0.0, |s, p| s + p[0] + p[1]);
        let mut se = 0.0;
        for e in &f.eps_p {
            se += e;
        }
        let h = res.history.last().unwrap();
        let got = [sx, sv, se, h.force_n_per_mm, h.external_work, h.energy.unwrap().contact_dissipated];
        let names =
            ["positions", "velocities", "plastic strains", "force", "piston work", "contact dissipated"];
        for ((name, g), w) in names.iter().zip(got).zip(want) {
            assert_eq!(g.to_bits(), w.to_bits(), "{integrator:?}: {name} {g:e} vs {w:e} before friction");
        }
    }
}

/// The paper's copper, perfectly plastic (sigma_y0 = 400 MPa).
fn plastic_copper() -> Material {
    Material { yield_stress: 400.0, ..elastic_copper() }
}

/// Mean platen pressure over 2k (k = sigma_y0/sqrt3) of a `w` x `h` strip (dx 0.1 mm)
/// pressed between two flat platens with Coulomb coefficient `mu`, the top one moving at
/// 5 m/s (ramped over 0.01 mm; quasi-static as the frictionless compression test), at 4 %
/// reduction: the top platen's force from its work over the last 0.01 mm of travel, over
/// the current width (area over gap). Returns (p/2k, current w/h).
fn rough_platens_sph(mu: f64, w: f64, h: f64) -> (f64, f64) {
    let (dx, speed, reduction, window) = (0.1, 5000.0, 0.04, 0.01);
    let motion = Motion { speed, ramp_time: 2.0 * 0.01 / speed };
    let top = Wall::Plate { point: [0.0, h], normal: [0.0, 1.0], motion };
    let bottom = Wall::Plate { point: [0.0, 0.0], normal: [0.0, -1.0], motion: Motion::FIXED };
    let setup = Setup {
        material: plastic_copper(),
        settings: SphSettings { spacing_mm: dx, ..SphSettings::default() },
        body: Body::rectangle([-0.5 * w, 0.0], w, h, dx).particles(),
        walls: vec![bottom, top],
        friction: vec![mu, mu],
    };
    let mut sim = Simulation::new(setup).unwrap();
    let advance = |sim: &mut Simulation, travel: f64| {
        let t = motion.time_at(travel);
        while sim.time() < t * (1.0 - 1e-12) {
            let t0 = sim.time();
            sim.step(t - t0).unwrap();
        }
    };
    let travel = reduction * h;
    advance(&mut sim, travel - window);
    let w0 = sim.wall_work(1);
    advance(&mut sim, travel);
    let force = (sim.wall_work(1) - w0) / window;
    let gap = h - travel;
    let width = (0..sim.len()).map(|a| sim.volume(a)).sum::<f64>() / gap;
    let two_k = 2.0 * 400.0 / 3f64.sqrt();
    (force / width / two_k, width / gap)
}

/// Issue 15: plane-strain compression of a strip between rough platens against the slab
/// method (Hosford & Caddell, *Metal Forming*, the slab analysis of plane-strain
/// compression with Coulomb friction): `p_mean / 2k = (exp(x) - 1) / x`, `x = mu w / h`,
/// at w/h = 4 and mu = 0.05 and 0.1, where the whole face slides (mu p < k everywhere) and
/// the slab method neglects only the redundant shear and the stress variation through the
/// height, a few per cent at w/h of 2 to 10 (the FEM's test of the same strip is within
/// 0.5 %). The tolerance is SPH's own on this thin strip (20 particles high): frictionless
/// it reads 2k + 3.5 % at 4 % reduction (+4.5 % at dx 0.05, +9.7 % at 8 %), so both are
/// held to 5 %; measured with friction: -0.4 % (mu 0.05) and -3.1 % (mu 0.1) of the slab
/// value, whose friction term is +12 % and +25 %.
#[test]
fn issue15_sph_rough_platens_match_the_slab_method() {
    let (w, h) = (8.0, 2.0);
    let (p0, _) = rough_platens_sph(0.0, w, h);
    eprintln!("frictionless platens: p/2k {p0:.4}");
    assert!((p0 - 1.0).abs() < 0.05, "frictionless p/2k {p0:.4}");
    for mu in [0.05, 0.1] {
        let (p, ratio) = rough_platens_sph(mu, w, h);
        let x = mu * ratio;
        let slab = x.exp_m1() / x;
        eprintln!(
            "mu {mu}: p/2k {p:.4}, slab {slab:.4} at w/h {ratio:.3} ({:+.2} %)",
            100.0 * (p / slab - 1.0)
        );
        assert!(p > p0, "mu {mu}: friction should raise the pressure ({p:.4} vs {p0:.4})");
        assert!((p / slab - 1.0).abs() < 0.05, "mu {mu}: p/2k {p:.4} vs slab {slab:.4}");
    }
}
