//! FEM Coulomb friction (issue #15, FEM half): a block under a normal and a tangential load
//! on a rough rigid plane (stick below mu N, slip at mu N), plane-strain compression
//! between rough platens against the slab method, and frictionless runs bitwise unchanged.

use ecap_fem::{Coulomb, FlatWall, IncrementReport, Mesh, Model, NewtonSettings, Solver};
use ecap_scene::{Element, Material, Quiet, ResolutionName, RunResult, Status, resolve_case};

/// Copper-like elastic-perfectly-plastic material (E 124 GPa, nu 0.33) of yield `sigma_y`.
fn material(sigma_y: f64) -> Material {
    Material {
        density: 8.96e-9,
        youngs_modulus: 124_000.0,
        poisson_ratio: 0.33,
        yield_stress: sigma_y,
        hardening_modulus: 0.0,
    }
}

/// Newton by the LU each step (exact), relative tolerance `tol`.
fn newton(tol: f64) -> NewtonSettings {
    NewtonSettings {
        tolerance: tol,
        max_iterations: 30,
        line_search: true,
        force_floor: 1e-3,
        krylov: false,
        step_limit: f64::INFINITY,
    }
}

/// A `w x h` block of `nx x ny` F-bar elements resting on the rigid plane y = 0 with
/// Coulomb friction `mu`, normal and tangential penalty `10 E / element`.
fn block_on_plane(w: f64, h: f64, nx: usize, ny: usize, mat: Material, constrained: Vec<usize>) -> Model {
    let mesh = Mesh::rectangle([0.0, 0.0], w, h, nx, ny);
    Model {
        mesh,
        material: mat,
        element: Element::Q4Fbar,
        constrained,
        obstacles: vec![Box::new(FlatWall::new([0.0, 0.0], [0.0, -1.0]))],
        penalty: 10.0 * mat.youngs_modulus / (w / nx as f64),
        gap_tolerance: 1e-9,
        loads: Vec::new(),
        vertices: Vec::new(),
    }
}

/// Force form of the inclined plane (quasi-static FEM): an elastic block pressed on a rough
/// plane by a dead normal load N with a dead tangential load T. At T = mu N / 2 the block
/// does not slide: an equilibrium exists (Newton converges under the dead load), the forces
/// balance, and the middle half of the face sticks (each node's tangential displacement
/// exactly its penalty elastic slip `t / k_t`); nodes near the ends do slip, outward (the
/// Poisson spread of the block under N, which friction only partly holds).
/// At T = 1.1 mu N there is no equilibrium and Newton must fail (the block slides off).
/// Dragged by its top face far beyond the elastic slip, every node slips, Newton
/// converges, and the tangential reaction is mu N (0.5 %).
#[test]
fn issue15_fem_block_sticks_below_mu_n_and_slides_at_mu_n() {
    let (w, h, nx, ny, mu) = (4.0, 0.5, 16, 2, 0.3);
    let mat = material(1e6);
    let n_total = 400.0;
    for fraction in [0.5, 1.1] {
        let mut m = block_on_plane(w, h, nx, ny, mat, Vec::new());
        let top = m.mesh.sets.top.clone();
        let bottom = m.mesh.sets.bottom.clone();
        let t_total = fraction * mu * n_total;
        let share = |i: usize| if i == 0 || i == top.len() - 1 { 0.5 } else { 1.0 } / (top.len() - 1) as f64;
        for (i, &n) in top.iter().enumerate() {
            m.loads.push((2 * n + 1, -n_total * share(i)));
            m.loads.push((2 * n, t_total * share(i)));
        }
        let k = m.penalty;
        let mut s = Solver::new(m).unwrap();
        s.set_friction(0, Coulomb { mu, stiffness: k }).unwrap();
        let mut outcome = Ok(0);
        for step in 1..=4 {
            s.load_factor = step as f64 / 4.0;
            match s.increment(&[], 0.0, &newton(1e-10)) {
                Ok(rep) => outcome = Ok(rep.slipping),
                Err(e) => {
                    outcome = Err(e);
                    break;
                }
            }
        }
        if fraction > 1.0 {
            assert!(outcome.is_err(), "T = {fraction} mu N found an equilibrium: {outcome:?}");
            eprintln!("T = {fraction} mu N: no equilibrium ({})", outcome.unwrap_err());
            continue;
        }
        let slipping = outcome.unwrap();
        let [fx, fy] = s.contact_force[0];
        assert!((fy - n_total).abs() < 1e-6 * n_total && (fx + t_total).abs() < 1e-6 * n_total, "{fx} {fy}");
        let f_n = |n: usize| k * (1e-9 - s.u[2 * n + 1]);
        let elastic = bottom.iter().map(|&n| mu * f_n(n) / k).fold(0.0, f64::max);
        // Measured, not asserted: the ends' slip and the shear under T move the face's mean a
        // few elastic slips; what holds the block is the stuck middle (below).
        let mean_ux = bottom.iter().map(|&n| s.u[2 * n]).sum::<f64>() / bottom.len() as f64;
        let max_ux = bottom.iter().map(|&n| s.u[2 * n].abs()).fold(0.0, f64::max);
        for &n in &bottom[bottom.len() / 4..3 * bottom.len() / 4] {
            let (t, ux) = (s.slip[n], s.u[2 * n]);
            assert!(t.abs() < mu * f_n(n), "middle node {n} on the cone");
            assert!((ux - t / k).abs() < 1e-12, "node {n}: u_x {ux:.3e} vs elastic slip {:.3e}", t / k);
        }
        eprintln!(
            "T = {fraction} mu N: T/N = {:.3}, {slipping} of {} nodes on the cone, mean bottom u_x {mean_ux:.3e} mm, \
             largest {max_ux:.3e} mm (largest elastic slip {elastic:.3e} mm)",
            -fx / fy,
            bottom.len()
        );
    }

    // Slip: the top face pressed down 1e-3 mm, then dragged 0.02 mm (about 1000 elastic slips).
    let mut constrained: Vec<usize> = Vec::new();
    let top_nodes = Mesh::rectangle([0.0, 0.0], w, h, nx, ny).sets.top;
    for &n in &top_nodes {
        constrained.push(2 * n);
        constrained.push(2 * n + 1);
    }
    let m = block_on_plane(w, h, nx, ny, mat, constrained.clone());
    let k = m.penalty;
    let mut s = Solver::new(m).unwrap();
    s.set_friction(0, Coulomb { mu, stiffness: k }).unwrap();
    let (press, drag) = (1e-3, 0.02);
    let mut iterations = Vec::new();
    for step in 1..=6 {
        let (dy, dx) = if step <= 2 {
            (press * step as f64 / 2.0, 0.0)
        } else {
            (press, drag * (step - 2) as f64 / 4.0)
        };
        let pres: Vec<f64> = constrained.iter().map(|&d| if d % 2 == 0 { dx } else { -dy }).collect();
        let rep = s.increment(&pres, 0.0, &newton(1e-10)).unwrap();
        iterations.push(rep.iterations);
        if step > 2 {
            assert_eq!(rep.slipping, nx + 1, "step {step}: every bottom node slides");
        }
    }
    let [fx, fy] = s.contact_force[0];
    let ratio = -fx / fy;
    eprintln!(
        "slide: T/N = {ratio:.9} (mu {mu}), Newton iterations {iterations:?}, dissipation {:.4e}",
        s.friction_work
    );
    assert!((ratio - mu).abs() < 5e-3 * mu, "tangential reaction {:.4} mu N", ratio / mu);
    // The dissipation is mu N times the slip, about the drag less the elastic slip and shear.
    let expect = mu * fy * drag;
    assert!(
        s.friction_work > 0.9 * expect && s.friction_work < 1.0001 * expect,
        "{} vs {expect}",
        s.friction_work
    );
}

/// A `a0 x height` strip of `n` F-bar elements on the rigid platen y = 0 (Coulomb friction
/// `mu` when positive), its left edge a symmetry plane (x fixed) and its top the piston
/// face (y prescribed, x free). Returns the solver, the top nodes, the bottom-right corner
/// node and the constrained dofs.
fn strip_on_platen(mu: f64, a0: f64, height: f64, n: [usize; 2]) -> (Solver, Vec<usize>, usize, Vec<usize>) {
    let mesh = Mesh::rectangle([0.0, 0.0], a0, height, n[0], n[1]);
    let top = mesh.sets.top.clone();
    let corner =
        *mesh.sets.bottom.iter().max_by(|&&p, &&q| mesh.nodes[p][0].total_cmp(&mesh.nodes[q][0])).unwrap();
    let left: Vec<usize> = (0..mesh.nodes.len()).filter(|&i| mesh.nodes[i][0] == 0.0).collect();
    let mut constrained: Vec<usize> = top.iter().map(|&t| 2 * t + 1).collect();
    constrained.extend(left.iter().map(|&l| 2 * l));
    let mut m = block_on_plane(a0, height, n[0], n[1], material(400.0), constrained.clone());
    m.mesh = mesh;
    let k = m.penalty;
    let mut s = Solver::new(m).unwrap();
    if mu > 0.0 {
        s.set_friction(0, Coulomb { mu, stiffness: k }).unwrap();
    }
    (s, top, corner, constrained)
}

/// Presses the strip's top from `*d` down to `target` mm with the ECAP run's cut-backs
/// (halve the sub-step until Newton converges), keeping each increment's report.
fn press_to(
    s: &mut Solver,
    constrained: &[usize],
    target: f64,
    (d, cut): (&mut f64, &mut u32),
    reports: &mut Vec<IncrementReport>,
) {
    while *d < target {
        let next = (*d + (target - *d) / f64::from(1u32 << *cut)).min(target);
        let pres: Vec<f64> = constrained.iter().map(|&c| if c % 2 == 1 { -next } else { 0.0 }).collect();
        match s.increment(&pres, 0.0, &newton(1e-9)) {
            Ok(rep) => {
                reports.push(rep);
                *d = next;
                *cut = cut.saturating_sub(1);
            }
            Err(_) if *cut < 8 => *cut += 1,
            Err(e) => panic!("at {:.4e} mm: {e}", *d),
        }
    }
}

/// Plane-strain compression of a strip `2 a0 x h0` of `n` elements (the quarter model,
/// symmetric about x = 0 and the mid-plane y = h0/2, which moves down as a shear-free piston)
/// on the rough rigid platen y = 0. Returns, per step, (mean platen pressure over 2k,
/// current half width a, current height h).
fn rough_platens(
    mu: f64,
    a0: f64,
    h0: f64,
    n: [usize; 2],
    reduction: f64,
    steps: usize,
) -> Vec<(f64, f64, f64)> {
    let (mut s, _, corner, constrained) = strip_on_platen(mu, a0, 0.5 * h0, n);
    let two_k = 2.0 * 400.0 / 3f64.sqrt();
    let mut out = Vec::new();
    let (mut d, mut cut, mut reports) = (0.0, 0u32, Vec::new());
    for step in 1..=steps {
        let target = 0.5 * h0 * reduction * step as f64 / steps as f64;
        press_to(&mut s, &constrained, target, (&mut d, &mut cut), &mut reports);
        let a = s.positions()[corner][0];
        let h = h0 - 2.0 * d;
        out.push((s.contact_force[0][1] / a / two_k, a, h));
    }
    let iterations: Vec<usize> = reports.iter().map(|r| r.iterations).collect();
    eprintln!("mu {mu}: {} increments for {steps} steps, Newton iterations {iterations:?}", iterations.len());
    out
}

/// Slab-method mean pressure of plane-strain compression with Coulomb sliding friction
/// over the whole face, `p_mean / 2k = (exp(x) - 1) / x`, `x = 2 mu a / h` = mu w / h
/// (w = 2a the width): integrating `dp/dx = -2 mu p / h` from `p = 2k` at the free edges.
fn slab_pressure(mu: f64, a: f64, h: f64) -> f64 {
    let x = 2.0 * mu * a / h;
    x.exp_m1() / x
}

/// Plane-strain compression between rough platens against the slab method (Hosford &
/// Caddell, *Metal Forming: Mechanics and Metallurgy*, the slab-analysis chapter's
/// plane-strain compression with Coulomb friction; Johnson & Mellor, *Engineering
/// Plasticity*, the same analysis), at width-to-height w/h = 4 and mu = 0.05 and 0.1, where
/// the whole face slides (mu p < k everywhere: mu exp(mu w/h) < 0.5) and the slip-line
/// solutions of rough-platen compression are close to the slab estimate: the slab method
/// neglects the redundant shear and the non-uniform stress through the height, a few per
/// cent at w/h of 2 to 10. Checked: frictionless platens give 2k (0.5 %), friction raises
/// the mean pressure, and it matches the slab value within 3 % (measured -0.5 % at mu 0.1).
/// At mu = 0.2 the slab's friction stress at the centre reaches 0.95 k, next to sticking,
/// outside its sliding assumption; the FEM, whose shear is capped by yield, is 4.6 % below.
#[test]
fn issue15_fem_rough_platens_match_the_slab_method() {
    let (a0, h0, n, reduction, steps) = (4.0, 2.0, [32, 8], 0.04, 16);
    let free = rough_platens(0.0, a0, h0, n, reduction, steps);
    let (p0, _, _) = *free.last().unwrap();
    eprintln!("frictionless platens: p/2k {p0:.4}");
    assert!((p0 - 1.0).abs() < 5e-3, "frictionless p/2k {p0:.4}");
    for mu in [0.05, 0.1] {
        let r = rough_platens(mu, a0, h0, n, reduction, steps);
        let (p, a, h) = *r.last().unwrap();
        let slab = slab_pressure(mu, a, h);
        eprintln!(
            "mu {mu}: p/2k {p:.4}, slab {slab:.4} at w/h {:.3} ({:+.2} %)",
            2.0 * a / h,
            100.0 * (p / slab - 1.0)
        );
        assert!(
            p > p0 * (1.0 + 0.5 * (slab - 1.0)),
            "mu {mu}: friction should raise the pressure ({p:.4} vs {p0:.4})"
        );
        assert!((p / slab - 1.0).abs() < 0.03, "mu {mu}: p/2k {p:.4} vs slab {slab:.4}");
    }
}

/// FNV-1a (64 bit) over the bits of every history value, every frame's point data and the
/// solver counts of `r`: the run's whole physical result, not its timings.
fn digest(r: &RunResult) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: [u8; 8]| {
        for b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for s in &r.history {
        for v in [s.stroke_mm, s.force_n_per_mm, s.kinetic, s.plastic_work, s.external_work] {
            eat(v.to_le_bytes());
        }
    }
    for f in &r.frames {
        eat(f.stroke_mm.to_le_bytes());
        let p = &f.points;
        for i in 0..p.len() {
            let vals = [p.position[i][0], p.position[i][1], p.velocity[i][0], p.velocity[i][1], p.eps_p[i]];
            for v in vals.into_iter().chain(p.stress[i]).chain([p.volume[i]]) {
                eat(v.to_le_bytes());
            }
        }
    }
    let c = &r.cost;
    for v in [c.steps, c.iterations, c.linear_iterations, c.factorisations] {
        eat(v.to_le_bytes());
    }
    h
}

/// mu = 0 runs the frictionless code: the bundled psi = 45° and psi = 0° cases at 2 mm give
/// bitwise the frictionless result (the digests were first taken from the code before
/// friction existed, main 58edb27, and retaken by this test when issue 11 moved the GMRES
/// preconditioner to single precision, when it limited the Newton step, when it took the
/// preconditioner's solve and the eigenprojections into its own loops, and when GMRES kept
/// its preconditioned basis), and no friction
/// state enters the result (no energy account, which only a run with friction keeps). A deliberate change of the FEM's
/// numbers must retake the digests (the failure prints them).
#[test]
fn issue15_fem_frictionless_is_bitwise_unchanged() {
    for (name, expect, steps) in
        [("fagan2012-psi45", 0x7900_ca74_8ef3_acd2u64, 81u64), ("fagan2012-psi0", 0xad01_aa1e_385d_3043, 81)]
    {
        let case = resolve_case(name).unwrap();
        assert_eq!(case.scene.die_friction, 0.0);
        let mut settings = case.fem_settings(ResolutionName::Coarse);
        settings.element_mm = 2.0;
        let r = ecap_fem::run(&case.scene, &settings, name, &Quiet).unwrap();
        assert_eq!(r.status, Status::Completed, "{name}: {}", r.reason);
        assert!(
            r.history.iter().all(|s| s.energy.is_none()),
            "{name}: a frictionless run kept a friction account"
        );
        let got = digest(&r);
        assert_eq!(
            (r.cost.steps, got),
            (steps, expect),
            "{name}: the frictionless result changed bitwise (increments, digest {got:#x})"
        );
    }
}

/// Plane-strain compression of the same strip between a rough rigid platen (an obstacle,
/// `set_friction`) and a rough piston (prescribed y, free x, `set_piston_friction`: the
/// normal force is the nodes' reaction): the half model about x = 0 over the whole height.
/// By the mid-plane's symmetry both faces carry the same friction, so the mean pressure is
/// the slab method's (as in the quarter-model test, 3 %) and the piston's tangential
/// reaction is mu times its normal one wherever the face slides. Newton ends
/// quadratically in every increment once the stick/slip set settles (the last step cuts the
/// residual a hundredfold; the tangent itself is checked against finite differences in
/// `model::tests`).
#[test]
fn issue15_fem_rough_piston_matches_the_slab_method() {
    let (a0, h0, n, reduction, steps, mu) = (4.0, 2.0, [32, 16], 0.04, 16, 0.1);
    let (mut s, top, corner, constrained) = strip_on_platen(mu, a0, h0, n);
    let k = s.model().penalty;
    s.set_piston_friction(Coulomb { mu, stiffness: k }).unwrap();
    let two_k = 2.0 * 400.0 / 3f64.sqrt();
    let (mut d, mut cut, mut reports) = (0.0, 0u32, Vec::new());
    for step in 1..=steps {
        press_to(
            &mut s,
            &constrained,
            h0 * reduction * step as f64 / steps as f64,
            (&mut d, &mut cut),
            &mut reports,
        );
    }
    let iterations: Vec<usize> = reports.iter().map(|r| r.iterations).collect();
    let ends: Vec<f64> = reports
        .iter()
        .filter_map(|r| match r.residuals[..] {
            [.., before, last] => Some(last / before),
            _ => None,
        })
        .collect();
    let a = s.positions()[corner][0];
    let h = h0 - d;
    let p_platen = s.contact_force[0][1] / a / two_k;
    let normal: f64 = -top.iter().map(|&t| s.force[2 * t + 1]).sum::<f64>();
    let p_piston = normal / a / two_k;
    let slab = slab_pressure(mu, a, h);
    // The piston face's tangential force: the sum of its nodes' friction, which the left
    // symmetry plane's reaction balances with the platen's.
    let shear: f64 = s.piston_slip.iter().map(|t| t.abs()).sum();
    eprintln!(
        "rough piston mu {mu}: platen p/2k {p_platen:.4}, piston p/2k {p_piston:.4}, slab {slab:.4} at w/h {:.3} \
         ({:+.2} %), piston shear / mu N {:.4}, dissipation {:.4e}, {} increments, Newton {iterations:?}",
        2.0 * a / h,
        100.0 * (p_piston / slab - 1.0),
        shear / (mu * normal),
        s.friction_work,
        iterations.len()
    );
    assert!((p_piston / p_platen - 1.0).abs() < 1e-6, "piston {p_piston} vs platen {p_platen}");
    assert!((p_piston / slab - 1.0).abs() < 0.03, "p/2k {p_piston:.4} vs slab {slab:.4}");
    // Friction only resists the outward flow: bounded by the cone and a good part of it.
    assert!(
        shear <= mu * normal * (1.0 + 1e-9) && shear > 0.5 * mu * normal,
        "shear {shear} vs mu N {}",
        mu * normal
    );
    let slowest = ends.iter().fold(0.0f64, |m, &r| m.max(r));
    assert!(slowest < 1e-2, "Newton's last step cut the residual only by {slowest:.2e}: {ends:?}");
}

/// The ECAP run with piston friction (psi = 45° at 2 mm): it completes, friction at the
/// piston dissipates energy and the account closes (piston work = plastic + elastic +
/// frictional dissipation + springs, 2 %), and the pressing force is not below the
/// frictionless run's.
#[test]
fn issue15_fem_ecap_with_piston_friction() {
    let mut case = resolve_case("fagan2012-psi45").unwrap();
    let mut settings = case.fem_settings(ResolutionName::Coarse);
    settings.element_mm = 2.0;
    let free = ecap_fem::run(&case.scene, &settings, "free", &Quiet).unwrap();
    case.file.contact.piston_friction = 0.1;
    case.scene = ecap_scene::validate::validate(&case.file, "piston-friction").unwrap();
    let r = ecap_fem::run(&case.scene, &settings, "piston-friction", &Quiet).unwrap();
    assert_eq!(r.status, Status::Completed, "{}", r.reason);
    let last = r.history.last().unwrap();
    let e = last.energy.as_ref().expect("a run with friction keeps its energy account");
    let sum = e.plastic + e.elastic + e.contact_dissipated + e.contact_stored;
    eprintln!(
        "piston friction 0.1: work {:.1}, plastic {:.1}, elastic {:.1}, friction {:.1}, springs {:.1}, residual {:+.3} %",
        e.input,
        e.plastic,
        e.elastic,
        e.contact_dissipated,
        e.contact_stored,
        100.0 * (e.input - sum) / e.input
    );
    assert!(e.contact_dissipated > 0.0, "no dissipation at the piston");
    assert!((e.input - sum).abs() < 0.02 * e.input, "energy account {sum} vs {}", e.input);
    let mean = |r: &RunResult| {
        let h: Vec<_> = r.history.iter().filter(|s| s.stroke_mm >= 0.5 * r.stroke_mm).collect();
        h.iter().map(|s| s.force_n_per_mm).sum::<f64>() / h.len() as f64
    };
    assert!(mean(&r) >= mean(&free) * (1.0 - 1e-3), "force {} vs frictionless {}", mean(&r), mean(&free));
}
