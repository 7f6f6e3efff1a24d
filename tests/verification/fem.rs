//! FEM verification (SPEC §3): patch test, locking, constitutive update, Newton convergence,
//! contact, and the ECAP runs. Each test states its reference and tolerance.

use ecap_fem::{FlatWall, IncrementReport, Mesh, Model, NewtonSettings, Solver};
use ecap_scene::{Element, Material, Quiet, ResolutionName, Status, resolve_case};
use nalgebra::{Matrix3, SymmetricEigen};

fn material(e: f64, nu: f64, sigma_y: f64, h: f64) -> Material {
    Material {
        density: 8.96e-9,
        youngs_modulus: e,
        poisson_ratio: nu,
        yield_stress: sigma_y,
        hardening_modulus: h,
    }
}

/// Copper alloy of the paper (E 124 GPa, nu 0.33, sigma_y0 400 MPa) with hardening `h`.
fn copper(h: f64) -> Material {
    material(124_000.0, 0.33, 400.0, h)
}

/// Newton controls; `floor` (N/mm) is the force scale below which residuals are absolute.
fn newton(tol: f64, floor: f64) -> NewtonSettings {
    NewtonSettings {
        tolerance: tol,
        max_iterations: 25,
        line_search: true,
        force_floor: floor,
        krylov: false,
        step_limit: f64::INFINITY,
    }
}

fn model(mesh: Mesh, mat: Material, element: Element, constrained: Vec<usize>) -> Model {
    Model {
        mesh,
        material: mat,
        element,
        constrained,
        obstacles: Vec::new(),
        penalty: 0.0,
        gap_tolerance: 0.0,
        loads: Vec::new(),
        vertices: Vec::new(),
    }
}

/// Hencky hyperelastic Cauchy stress `[xx, yy, zz, xy]` for an in-plane F (plane strain):
/// `tau = K tr(eps) I + 2G dev(eps)`, `eps = 1/2 ln(F F^T)`, `sigma = tau / J`.
fn hencky_stress(f: [[f64; 2]; 2], mat: &Material) -> [f64; 4] {
    let f3 = Matrix3::new(f[0][0], f[0][1], 0.0, f[1][0], f[1][1], 0.0, 0.0, 0.0, 1.0);
    let b = f3 * f3.transpose();
    let eig = SymmetricEigen::new(b);
    let ln = eig.eigenvalues.map(|l| 0.5 * l.ln());
    let eps = eig.eigenvectors * Matrix3::from_diagonal(&ln) * eig.eigenvectors.transpose();
    let tr = eps.trace();
    let (k, g) = (mat.bulk_modulus(), mat.shear_modulus());
    let tau = Matrix3::identity() * (k * tr) + (eps - Matrix3::identity() * (tr / 3.0)) * (2.0 * g);
    let j = f3.determinant();
    [tau[(0, 0)] / j, tau[(1, 1)] / j, tau[(2, 2)] / j, tau[(0, 1)] / j]
}

/// Distorted 2x2 patch on [0,2]^2: the inner and mid-side nodes moved off the grid.
fn distorted_patch() -> Mesh {
    let mut mesh = Mesh::rectangle([0.0, 0.0], 2.0, 2.0, 2, 2);
    mesh.nodes[1] = [0.9, 0.05];
    mesh.nodes[3] = [-0.1, 0.9];
    mesh.nodes[4] = [1.15, 0.8];
    mesh.nodes[5] = [2.1, 1.2];
    mesh.nodes[7] = [1.2, 1.9];
    mesh
}

/// Runs the patch with every boundary node prescribed to `u = A X` in `steps` increments
/// and returns the solver.
fn run_patch(element: Element, a: [[f64; 2]; 2], steps: usize, mat: Material) -> Solver {
    let mesh = distorted_patch();
    let boundary = mesh.sets.boundary.clone();
    let constrained: Vec<usize> = boundary.iter().flat_map(|&n| [2 * n, 2 * n + 1]).collect();
    let nodes = mesh.nodes.clone();
    let mut solver = Solver::new(model(mesh, mat, element, constrained)).unwrap();
    for s in 1..=steps {
        let l = s as f64 / steps as f64;
        let prescribed: Vec<f64> = boundary
            .iter()
            .flat_map(|&n| {
                let x = nodes[n];
                [l * (a[0][0] * x[0] + a[0][1] * x[1]), l * (a[1][0] * x[0] + a[1][1] * x[1])]
            })
            .collect();
        solver.increment(&prescribed, 0.0, &newton(1e-12, 1e-3)).unwrap();
    }
    solver
}

#[test]
fn fem_patch_test_constant_stress_small_and_large_strain() {
    let mat = material(124_000.0, 0.33, 1e12, 0.0);
    let cases = [("small", [[1e-4, 0.5e-4], [0.3e-4, -2e-4]], 1), ("large", [[0.4, 0.3], [-0.2, -0.3]], 10)];
    for element in [Element::Q4Fbar, Element::Q4] {
        for (name, a, steps) in cases {
            let solver = run_patch(element, a, steps, mat);
            let expect = hencky_stress([[1.0 + a[0][0], a[0][1]], [a[1][0], 1.0 + a[1][1]]], &mat);
            let scale = expect.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut worst = 0.0f64;
            for e in &solver.stress {
                for gp in e {
                    for c in 0..4 {
                        worst = worst.max((gp[c] - expect[c]).abs() / scale);
                    }
                }
            }
            assert!(worst < 1e-10, "{element:?} {name} strain: stress deviates by {worst:.2e} (relative)");
            eprintln!("patch {element:?} {name}: max relative stress deviation {worst:.2e}");
        }
    }
}

/// Cantilever, plane strain, nu = 0.4999, tip shear: Timoshenko beam deflection
/// `P L^3 / (3 E' I) + P L / (kappa G A)`, `E' = E / (1 - nu^2)`, kappa = 5/6.
fn cantilever_tip(element: Element, ny: usize) -> f64 {
    let (l, h, e, nu, p) = (10.0, 1.0, 1000.0, 0.4999, 1e-3);
    let nx = 10 * ny;
    let mesh = Mesh::rectangle([0.0, 0.0], l, h, nx, ny);
    let constrained: Vec<usize> = mesh.sets.left.iter().flat_map(|&n| [2 * n, 2 * n + 1]).collect();
    let right = mesh.sets.right.clone();
    let mut m = model(mesh, material(e, nu, 1e12, 0.0), element, constrained);
    // Uniform traction on the end: consistent nodal forces, half at the corners.
    m.loads = right
        .iter()
        .enumerate()
        .map(|(i, &n)| {
            let w = if i == 0 || i == ny { 0.5 } else { 1.0 };
            (2 * n + 1, -p * w / ny as f64)
        })
        .collect();
    let mut solver = Solver::new(m).unwrap();
    solver.load_factor = 1.0;
    let nc = solver.model().constrained.len();
    // nu = 0.4999: K/G = 5000 amplifies round-off in det F; 1e-7 is the residual floor.
    solver.increment(&vec![0.0; nc], 0.0, &newton(1e-6, 1e-12)).unwrap();
    -right.iter().map(|&n| solver.u[2 * n + 1]).sum::<f64>() / right.len() as f64
}

#[test]
fn fem_locking_cantilever_fbar_converges_q4_locks() {
    let (l, h, e, nu, p) = (10.0f64, 1.0f64, 1000.0f64, 0.4999f64, 1e-3f64);
    let ep = e / (1.0 - nu * nu);
    let g = e / (2.0 * (1.0 + nu));
    let reference = p * l.powi(3) / (3.0 * ep * h.powi(3) / 12.0) + p * l / (5.0 / 6.0 * g * h);
    let fbar: Vec<f64> = [1, 2, 4, 8].iter().map(|&ny| cantilever_tip(Element::Q4Fbar, ny)).collect();
    // Self-convergence: successive refinements change the tip less and less...
    let changes: Vec<f64> = fbar.windows(2).map(|w| (w[1] - w[0]).abs() / reference).collect();
    for w in changes.windows(2) {
        assert!(w[1] < 0.5 * w[0], "F-bar tip {fbar:?} does not converge (changes {changes:?})");
    }
    // ...towards the beam solution (itself about 1 % off the 2D clamp and end traction).
    for (ny, d) in [(4, fbar[2]), (8, fbar[3])] {
        let err = (d - reference).abs() / reference;
        assert!(
            err < 0.02,
            "F-bar {}x{ny}: tip {d:.5e} vs reference {reference:.5e} ({:.2} %)",
            10 * ny,
            100.0 * err
        );
    }
    let q4 = cantilever_tip(Element::Q4, 8);
    eprintln!("cantilever: reference {reference:.5e}, F-bar ny=1,2,4,8 {fbar:?}, Q4 ny=8 {q4:.5e}");
    assert!(q4 < 0.1 * reference, "plain Q4 should lock at nu = 0.4999: tip {q4:.3e} vs {reference:.3e}");
}

/// Plane-strain compression between frictionless platens of `nx x nx` elements of a
/// 1 mm (one element) or 2 mm block; the bottom a rigid flat wall (block) or prescribed
/// (one element). Returns (log strain, |tau_yy| = J |sigma_yy| at every quadrature point,
/// eps_p, platen force per current width / J). The exponential-map yield surface lives in
/// Kirchhoff stress; the Cauchy stress differs by J = 1 + p/K (0.2-0.5 % here).
fn compress(
    nx: usize,
    with_wall: bool,
    mat: Material,
    steps: usize,
    total: f64,
) -> Vec<(f64, Vec<f64>, f64, f64)> {
    let size = if nx == 1 { 1.0 } else { 2.0 };
    let mesh = Mesh::rectangle([0.0, 0.0], size, size, nx, nx);
    let top = mesh.sets.top.clone();
    let bottom = mesh.sets.bottom.clone();
    let mut constrained: Vec<usize> = top.iter().map(|&n| 2 * n + 1).collect();
    constrained.push(0);
    if !with_wall {
        constrained.extend(bottom.iter().skip(1).map(|&n| 2 * n + 1));
        constrained.push(1);
    }
    let mut m = model(mesh, mat, Element::Q4Fbar, constrained);
    if with_wall {
        m.obstacles.push(Box::new(FlatWall::new([0.0, 0.0], [0.0, -1.0])));
        m.penalty = 10.0 * mat.youngs_modulus / (size / nx as f64);
        m.gap_tolerance = 1e-9;
    }
    let mut solver = Solver::new(m).unwrap();
    let nc = solver.model().constrained.len();
    let mut out = Vec::new();
    for s in 1..=steps {
        let d = total * s as f64 / steps as f64;
        let mut pres = vec![0.0; nc];
        pres[..top.len()].fill(-d);
        solver.increment(&pres, 0.0, &newton(1e-10, 1e-3)).unwrap();
        let pos = solver.positions();
        let height = pos[top[0]][1] - pos[bottom[0]][1];
        let width = pos[*bottom.last().unwrap()][0] - pos[bottom[0]][0];
        let top_dofs: Vec<usize> = top.iter().map(|&n| 2 * n + 1).collect();
        let force = -solver.reaction(&top_dofs);
        let j = width * height / (size * size);
        let tyy: Vec<f64> = solver.stress.iter().flat_map(|e| e.iter().map(|s| -s[1] * j)).collect();
        let eps_p = solver.eps_p()[0][0];
        out.push(((size / height).ln(), tyy, eps_p, force * j / width));
    }
    out
}

#[test]
fn fem_plane_strain_compression_plateau_and_hardening() {
    let plateau = 2.0 / 3f64.sqrt() * 400.0;
    for (nx, wall) in [(1, false), (4, true)] {
        // H = 0: elastic slope E/(1 - nu^2) first, then the plateau (2/sqrt3) sigma_y0.
        let mat = copper(0.0);
        let hist = compress(nx, wall, mat, 40, 0.3 * if nx == 1 { 1.0 } else { 2.0 });
        let (eps, s, _, _) = &hist[hist.len() - 1];
        let plateau_found = s[0];
        // 1e-4 for the homogeneous element; 2e-3 on the block, whose penalty wall lets the
        // corner nodes penetrate less than the inner ones (slightly inhomogeneous).
        let tol = if wall { 2e-3 } else { 1e-4 };
        for v in s {
            assert!(
                (v - plateau).abs() < tol * plateau,
                "{nx}x{nx}: plateau {v:.3} vs {plateau:.3} at eps {eps:.3}"
            );
        }
        let elastic = compress(nx, wall, mat, 1, 1e-4 * if nx == 1 { 1.0 } else { 2.0 });
        let (e0, s0, _, _) = &elastic[0];
        let ep = mat.youngs_modulus / (1.0 - mat.poisson_ratio.powi(2));
        assert!((s0[0] / e0 - ep).abs() < 2e-3 * ep, "elastic modulus {:.1} vs {ep:.1}", s0[0] / e0);
        // H = 1.86 GPa: sigma = (2/sqrt3)(sigma_y0 + H eps_p); slope 4H/3 in log strain.
        let h = 1860.0;
        let hist = compress(nx, wall, copper(h), 40, 0.3 * if nx == 1 { 1.0 } else { 2.0 });
        let (e1, s1, p1, _) = &hist[19];
        let (e2, s2, p2, f2) = &hist[39];
        for (s, p) in [(s1, p1), (s2, p2)] {
            let expect = 2.0 / 3f64.sqrt() * (400.0 + h * p);
            assert!((s[0] - expect).abs() < 1e-3 * expect, "{nx}x{nx}: {:.3} vs {expect:.3}", s[0]);
        }
        let slope = (s2[0] - s1[0]) / (e2 - e1);
        eprintln!(
            "compression {nx}x{nx}: plateau tau_yy {plateau_found:.3} (expect {plateau:.3}), E' {:.0} \
             (expect {ep:.0}), hardening slope {slope:.1} (4H/3 = {:.1})",
            s0[0] / e0,
            4.0 * h / 3.0
        );
        assert!(
            (slope - 4.0 * h / 3.0).abs() < 0.03 * 4.0 * h / 3.0,
            "hardening slope {slope:.1} vs {:.1}",
            4.0 * h / 3.0
        );
        // Equilibrium: the platen force per unit width equals the stress (1e-6; 1e-3 on the
        // block, whose corner nodes penetrate the penalty wall less than the inner ones).
        let tol = if wall { 1e-3 } else { 1e-6 };
        assert!((f2 - s2[0]).abs() < tol * s2[0], "platen force {f2} vs stress {}", s2[0]);
    }
}

#[test]
fn fem_large_rigid_rotation_no_spurious_stress() {
    let mat = copper(1860.0);
    let mesh = Mesh::rectangle([0.0, 0.0], 2.0, 2.0, 2, 2);
    let boundary = mesh.sets.boundary.clone();
    let nodes = mesh.nodes.clone();
    let constrained: Vec<usize> = boundary.iter().flat_map(|&n| [2 * n, 2 * n + 1]).collect();
    let mut solver = Solver::new(model(mesh, mat, Element::Q4Fbar, constrained)).unwrap();
    let apply = |solver: &mut Solver, f: [[f64; 2]; 2]| {
        let pres: Vec<f64> = boundary
            .iter()
            .flat_map(|&n| {
                let x = nodes[n];
                [f[0][0] * x[0] + f[0][1] * x[1] - x[0], f[1][0] * x[0] + f[1][1] * x[1] - x[1]]
            })
            .collect();
        solver.increment(&pres, 0.0, &newton(1e-10, 1.0)).unwrap();
    };
    // Pure rotation to 90 degrees from the stress-free state: the stress stays zero.
    for k in 1..=18 {
        let t = (5.0 * k as f64).to_radians();
        apply(&mut solver, [[t.cos(), -t.sin()], [t.sin(), t.cos()]]);
    }
    let max0 = solver.stress.iter().flatten().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(max0 < 1e-8 * mat.yield_stress, "rigid rotation from rest: spurious stress {max0:.2e} MPa");
    // Back to rest, stretch 2 % (plastic), then rotate rigidly by 90 degrees in 18 steps.
    let mut solver = Solver::new(model(
        Mesh::rectangle([0.0, 0.0], 2.0, 2.0, 2, 2),
        mat,
        Element::Q4Fbar,
        solver.model().constrained.clone(),
    ))
    .unwrap();
    let stretch = [[1.02, 0.0], [0.0, 1.0]];
    for k in 1..=4 {
        let l = k as f64 / 4.0;
        apply(&mut solver, [[1.0 + 0.02 * l, 0.0], [0.0, 1.0]]);
    }
    let s0 = solver.stress[0][0];
    let p0 = solver.eps_p()[0][0];
    assert!(p0 > 0.0, "the stretch should yield");
    for k in 1..=18 {
        let t = (5.0 * k as f64).to_radians();
        let (c, s) = (t.cos(), t.sin());
        let r = [[c, -s], [s, c]];
        let f = [
            [
                r[0][0] * stretch[0][0] + r[0][1] * stretch[1][0],
                r[0][0] * stretch[0][1] + r[0][1] * stretch[1][1],
            ],
            [
                r[1][0] * stretch[0][0] + r[1][1] * stretch[1][0],
                r[1][0] * stretch[0][1] + r[1][1] * stretch[1][1],
            ],
        ];
        apply(&mut solver, f);
    }
    // After 90 degrees: sigma = R sigma0 R^T swaps xx and yy, flips xy; eps_p unchanged.
    let expect = [s0[1], s0[0], s0[2], -s0[3]];
    for e in &solver.stress {
        for gp in e {
            for c in 0..4 {
                assert!(
                    (gp[c] - expect[c]).abs() < 1e-8 * mat.yield_stress,
                    "rotated stress {gp:?} vs {expect:?}"
                );
            }
        }
    }
    for e in solver.eps_p() {
        for p in e {
            assert!((p - p0).abs() < 1e-12, "rigid rotation changed eps_p: {p} vs {p0}");
        }
    }
}

/// Block (bottom cut along an incline of `alpha`) in the corner between the incline and a
/// vertical wall, pressed down by its top face (free to slide sideways).
/// `krylov`: Newton steps by preconditioned GMRES instead of the LU (the ECAP run's choice);
/// `step_limit`: the largest correction of a Newton step, mm.
fn wedge_block(
    alpha: f64,
    press: f64,
    steps: usize,
    krylov: bool,
    step_limit: f64,
) -> (Solver, Vec<IncrementReport>, Vec<usize>) {
    let (w, h, n) = (4.0, 4.0, 8);
    let mut mesh = Mesh::rectangle([0.0, 0.0], w, h, n, n);
    for p in mesh.nodes.iter_mut() {
        p[1] += p[0] * alpha.tan() * (1.0 - p[1] / h);
    }
    let top = mesh.sets.top.clone();
    let top_dofs: Vec<usize> = top.iter().map(|&t| 2 * t + 1).collect();
    let mut m = model(mesh, copper(1860.0), Element::Q4Fbar, top_dofs.clone());
    m.obstacles.push(Box::new(FlatWall::new([0.0, 0.0], [alpha.sin(), -alpha.cos()])));
    m.obstacles.push(Box::new(FlatWall::new([0.0, 0.0], [-1.0, 0.0])));
    m.penalty = 10.0 * 124_000.0 / (w / n as f64);
    m.gap_tolerance = 1e-9;
    let mut solver = Solver::new(m).unwrap();
    let mut reports = Vec::new();
    for s in 1..=steps {
        let d = press * s as f64 / steps as f64;
        reports.push(
            solver
                .increment(
                    &vec![-d; top.len()],
                    0.0,
                    &NewtonSettings { krylov, step_limit, ..newton(1e-11, 1e-3) },
                )
                .unwrap(),
        );
    }
    (solver, reports, top_dofs)
}

#[test]
fn fem_contact_inclined_wall_equilibrium_and_penetration() {
    let alpha = 20f64.to_radians();
    let (solver, reports, top_dofs) = wedge_block(alpha, 0.2, 8, false, f64::INFINITY);
    let p = -solver.reaction(&top_dofs);
    assert!(solver.plastic_work > 0.0 && p > 0.0, "the block should be pressed past yield");
    let [incline, wall] = [solver.contact_force[0], solver.contact_force[1]];
    // Frictionless equilibrium: incline force N1 (-sin a, cos a), wall force (N2, 0),
    // N1 cos a = P, N2 = N1 sin a.
    let n1 = p / alpha.cos();
    assert!(
        (incline[0] + n1 * alpha.sin()).abs() < 1e-6 * n1,
        "incline x: {} vs {}",
        incline[0],
        -n1 * alpha.sin()
    );
    assert!(
        (incline[1] - n1 * alpha.cos()).abs() < 1e-6 * n1,
        "incline y: {} vs {}",
        incline[1],
        n1 * alpha.cos()
    );
    assert!(
        (wall[0] - p * alpha.tan()).abs() < 1e-6 * n1 && wall[1].abs() < 1e-9 * n1,
        "wall force {wall:?}"
    );
    // Penetration: the penalty k = 10 E/h gives d ~ p h / (10 E), about 4e-4 h at yield.
    let h = 0.5;
    let pen = reports.last().unwrap().max_penetration;
    eprintln!("wedge: P {p:.2} N/mm, incline {incline:?}, wall {wall:?}, penetration {pen:.3e} mm");
    assert!(pen > 0.0 && pen < 1e-3 * h, "penetration {pen:.3e} mm, tolerance {:.3e} mm", 1e-3 * h);
}

#[test]
fn fem_newton_converges_quadratically_with_plasticity_and_contact() {
    // Both linear solvers: the LU, and GMRES on the symmetric-part preconditioner with the
    // forcing term of `Solver::solve_into` (an inexact Newton step must keep the rate).
    for krylov in [false, true] {
        let (_, reports, _) = wedge_block(20f64.to_radians(), 0.2, 8, krylov, f64::INFINITY);
        let mut rates = Vec::new();
        for rep in &reports {
            assert!(
                rep.plastic_work > 0.0 && rep.active_contacts > 0,
                "plasticity and contact must be active"
            );
            let r = &rep.residuals;
            // Pairs in the asymptotic range, above the round-off floor (about 1e-12 here).
            for k in 0..r.len().saturating_sub(1) {
                if r[k] < 1e-2 && r[k + 1] > 1e-11 {
                    rates.push(r[k + 1].ln() / r[k].ln());
                }
            }
        }
        assert!(!rates.is_empty(), "no iterates in the asymptotic range");
        let mean = rates.iter().sum::<f64>() / rates.len() as f64;
        let min = rates.iter().cloned().fold(f64::INFINITY, f64::min);
        eprintln!(
            "Newton (krylov {krylov}): log r_k+1 / log r_k over {} asymptotic pairs: mean {mean:.2}, min {min:.2}",
            rates.len()
        );
        for rep in &reports {
            eprintln!(
                "  residuals {:?}",
                rep.residuals.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>()
            );
        }
        assert!(
            (1.7..=2.6).contains(&mean) && min > 1.4,
            "krylov {krylov}: log r_k+1 / log r_k: mean {mean:.2}, min {min:.2}, all {rates:.2?}"
        );
    }
}

/// Issue 11's Newton step limit (`ecap_fem::model::limit_step`) changes the path of the
/// iterates, not the equilibrium they reach: the wedge block pressed with every correction
/// limited to 1/40 of an element (0.0125 mm, a quarter of the top's 0.05 mm increments, so it
/// binds) ends at the unlimited run's nodal positions and reaction to the Newton tolerance.
#[test]
fn issue11_step_limit_keeps_the_equilibrium() {
    let alpha = 20f64.to_radians();
    let (free, free_reports, top) = wedge_block(alpha, 0.4, 8, true, f64::INFINITY);
    let (limited, limited_reports, _) = wedge_block(alpha, 0.4, 8, true, 0.5 / 40.0);
    let its = |r: &[IncrementReport]| r.iter().map(|r| r.iterations).sum::<usize>();
    assert!(
        its(&limited_reports) > its(&free_reports),
        "the limit did not bind: {} Newton steps limited, {} free",
        its(&limited_reports),
        its(&free_reports)
    );
    let gap = free
        .positions()
        .iter()
        .zip(limited.positions())
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .fold(0.0f64, f64::max);
    let (p, q) = (free.reaction(&top), limited.reaction(&top));
    eprintln!("step limit: largest position difference {gap:.2e} mm, reactions {p} / {q} N/mm");
    assert!(gap < 1e-8, "the limited run ends {gap:.2e} mm away from the unlimited one");
    assert!((p - q).abs() < 1e-8 * p.abs(), "reactions {p} vs {q} N/mm");
}

fn finite_frames(r: &ecap_scene::RunResult) -> bool {
    r.frames.iter().all(|f| {
        let p = &f.points;
        p.position.iter().chain(&p.velocity).all(|v| v[0].is_finite() && v[1].is_finite())
            && p.eps_p.iter().chain(&p.volume).all(|v| v.is_finite())
            && p.stress.iter().all(|s| s.iter().all(|v| v.is_finite()))
    }) && r.history.iter().all(|h| h.force_n_per_mm.is_finite() && h.plastic_work.is_finite())
}

#[test]
fn fem_ecap_psi45_coarse_full_stroke() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let settings = case.fem_settings(ResolutionName::Coarse);
    assert_eq!(settings.element_mm, 0.625);
    let r = ecap_fem::run(&case.scene, &settings, "fagan2012-psi45", &Quiet).unwrap();
    assert_eq!(r.status, Status::Completed, "{}", r.reason);
    assert!((r.stroke_reached_mm - case.scene.stroke).abs() < 1e-9);
    assert_eq!(r.frames.len(), case.scene.frames.len());
    assert!(finite_frames(&r));
    // Energy: piston work = plastic work + stored elastic energy (a few % at most).
    let last = r.history.last().unwrap();
    assert!((last.external_work - last.plastic_work).abs() < 0.03 * last.external_work, "{last:?}");
    // Mean force over the second half vs the Iwahashi work estimate sigma_y0 eps W:
    // eps = (2 cot(phi/2 + psi/2) + psi csc(phi/2 + psi/2)) / sqrt3 = 0.969, 4.85 kN/mm.
    let half: f64 = (45f64 + 22.5).to_radians();
    let eps = (2.0 / half.tan() + 45f64.to_radians() / half.sin()) / 3f64.sqrt();
    let estimate = 400.0 * eps * 12.5;
    let mean = r.summary().mean_force_n_per_mm.unwrap();
    eprintln!(
        "psi45 0.625 mm: {} increments, {} iterations, {:.1} s, mean force {mean:.0} N/mm (estimate {estimate:.0})",
        r.cost.steps, r.cost.iterations, r.cost.wall_s
    );
    assert!((0.8..=1.02).contains(&(mean / estimate)), "mean force {mean:.0} N/mm vs estimate {estimate:.0}");
    // No node left the die beyond the penetration tolerance.
    let f = r.final_frame().unwrap();
    let tol = settings.max_penetration_ratio * settings.element_mm;
    assert!(f.points.position.iter().all(|p| case.scene.die.distance(*p) < tol));
}

#[test]
fn fem_ecap_psi0_sharp_corner_completes_or_fails_cleanly() {
    let case = resolve_case("fagan2012-psi0").unwrap();
    let mut settings = case.fem_settings(ResolutionName::Coarse);
    settings.element_mm = 1.25;
    let r = ecap_fem::run(&case.scene, &settings, "fagan2012-psi0", &Quiet).unwrap();
    assert!(finite_frames(&r), "non-finite values in the result");
    assert!(!r.frames.is_empty());
    match r.status {
        Status::Completed => {
            assert!((r.stroke_reached_mm - case.scene.stroke).abs() < 1e-9);
            // Slip-line field of the frictionless sharp 90-degree die (Segal): p = 2k,
            // k = sigma_y0 / sqrt3, so F = 2k W = 5.77 kN/mm; 10 % for the coarse mesh.
            let slip_line = 2.0 * 400.0 / 3f64.sqrt() * 12.5;
            let mean = r.summary().mean_force_n_per_mm.unwrap();
            assert!(
                (mean / slip_line - 1.0).abs() < 0.1,
                "mean force {mean:.0} vs slip line {slip_line:.0} N/mm"
            );
        }
        Status::Failed => {
            assert!(!r.reason.is_empty());
            let last = r.frames.last().unwrap();
            assert!((last.stroke_mm - r.stroke_reached_mm).abs() < 1e-12);
        }
        Status::NotImplemented => panic!("FEM not implemented"),
    }
}

/// The psi45 case file with another die, hardening and a shorter stroke, validated like
/// any user's case (the billet rests on the new die).
fn variant(phi_deg: f64, psi_deg: f64, hardening: f64, stroke: f64) -> ecap_scene::Scene {
    let mut f = resolve_case("fagan2012-psi45").unwrap().file;
    f.die.channel_angle_deg = phi_deg;
    f.die.outer_angle_deg = psi_deg;
    f.material.hardening_modulus_mpa = hardening;
    f.process.stroke_mm = stroke;
    f.process.frames = Vec::new();
    ecap_scene::validate::validate(&f, "issue11-variant").unwrap()
}

/// Runs `scene` at element size `h` with the case's other FEM settings.
fn run_at(scene: &ecap_scene::Scene, h: f64, name: &str) -> ecap_scene::RunResult {
    let mut settings = resolve_case("fagan2012-psi45").unwrap().fem_settings(ResolutionName::Coarse);
    settings.element_mm = h;
    ecap_fem::run(scene, &settings, name, &Quiet).unwrap()
}

/// Depth of the die's inner vertex (the origin) inside the billet's current boundary
/// polygon, mm (<= 0: the vertex is outside the billet, it indents no edge).
fn vertex_depth(r: &ecap_scene::RunResult) -> f64 {
    let f = r.final_frame().unwrap();
    let loop_: Vec<[f64; 2]> = r.surfaces.boundary.iter().map(|&n| f.points.position[n as usize]).collect();
    let mut inside = false;
    let mut dist = f64::INFINITY;
    for k in 0..loop_.len() {
        let (a, b) = (loop_[k], loop_[(k + 1) % loop_.len()]);
        if (a[1] > 0.0) != (b[1] > 0.0) && 0.0 < a[0] + (b[0] - a[0]) * (0.0 - a[1]) / (b[1] - a[1]) {
            inside = !inside;
        }
        let d = [b[0] - a[0], b[1] - a[1]];
        let t = (-(a[0] * d[0] + a[1] * d[1]) / (d[0] * d[0] + d[1] * d[1])).clamp(0.0, 1.0);
        dist = dist.min((a[0] + t * d[0]).hypot(a[1] + t * d[1]));
    }
    if inside { dist } else { -dist }
}

/// Issue #11: at 0.25 mm the sharp inner corner stalled psi45 at 2.4 mm of stroke (a node
/// at the vertex, the normal jumping between the walls). With the wall normals and the
/// continuous penalty onset (contact module header) the first 3 mm complete, no node is
/// deeper in the die than the penetration limit, and the vertex does not cut the billet.
#[test]
fn issue11_sharp_inner_corner_quarter_mm_passes_the_old_stall() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let mut scene = case.scene.clone();
    scene.stroke = 3.0;
    let r = run_at(&scene, 0.25, "issue11-corner");
    assert_eq!(r.status, Status::Completed, "{}", r.reason);
    assert!(finite_frames(&r));
    let f = r.final_frame().unwrap();
    assert!(f.points.position.iter().all(|p| scene.die.distance(*p) < 0.25 * 0.25));
    // The vertex cuts the billet's edge by no more than a tenth of an element.
    let depth = vertex_depth(&r);
    assert!(depth < 0.1 * 0.25, "the vertex indents the billet by {depth:.4} mm");
}

/// Issue #11: the coarse psi = 0 die (sharp inner and outer corners) completes the full
/// stroke, and the mean force of the second half is within 10 % of the slip-line 2k W
/// (the coarse mesh's discretisation error; the 0.25 mm check holds it to 1.5 %).
#[test]
fn issue11_sharp_psi0_coarse_completes() {
    let case = resolve_case("fagan2012-psi0").unwrap();
    let r = run_at(&case.scene, 1.25, "issue11-psi0");
    assert_eq!(r.status, Status::Completed, "{}", r.reason);
    assert!(finite_frames(&r));
    let slip_line = 2.0 * 400.0 / 3f64.sqrt() * 12.5;
    let mean = r.summary().mean_force_n_per_mm.unwrap();
    assert!((mean / slip_line - 1.0).abs() < 0.1, "mean force {mean:.0} vs slip line {slip_line:.0} N/mm");
}

/// Issue #11 (random dies): at phi 119.26, psi 22.48 deg node 0 reached the exit end of the
/// outer arc at 3.94 mm of stroke and Newton crept along the wall to the increment floor:
/// inside the die beyond the arc's end the distance is to the end point, but the contact
/// took the wall's normal there. The die completes its 12 mm stroke at W/6 elements.
#[test]
fn issue11_a_node_past_the_outer_arc_end_converges() {
    let scene = variant(119.26, 22.48, 0.0, 12.0);
    let r = run_at(&scene, scene.billet_width / 6.0, "issue11-arc-end");
    assert_eq!(r.status, Status::Completed, "{}", r.reason);
    assert!(finite_frames(&r));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(40))]

    /// Issue #11: every valid die completes (phi in [60, 150] deg, psi in [0, 180 - phi],
    /// perfectly plastic or H = 4.65 sigma_y0), coarse mesh W/6, stroke 12 mm (the head
    /// past the corner).
    #[test]
    fn issue11_random_dies_complete(phi in 60.0f64..150.0, psi_frac in 0.0f64..1.0, hard in proptest::bool::ANY) {
        let psi = psi_frac * (180.0 - phi);
        let h_mod = if hard { 4.65 * 400.0 } else { 0.0 };
        let scene = variant(phi, psi, h_mod, 12.0);
        let r = run_at(&scene, scene.billet_width / 6.0, "issue11-random");
        proptest::prop_assert_eq!(r.status, Status::Completed, "phi {} psi {} H {}: {}", phi, psi, h_mod, r.reason);
        proptest::prop_assert!(finite_frames(&r));
    }
}

/// Results do not depend on the thread count: the same psi45 run (2 mm, 4 mm stroke) and a
/// 17k-dof solve (above the parallel-LU threshold) in pools of 1 and 2 threads are
/// bitwise equal.
#[test]
fn fem_results_independent_of_thread_count() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let mut scene = case.scene.clone();
    scene.stroke = 4.0;
    let pool = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let runs: Vec<_> = [1, 2].iter().map(|&n| pool(n).install(|| run_at(&scene, 2.0, "threads"))).collect();
    let bits = |r: &ecap_scene::RunResult| {
        let f = r.final_frame().unwrap();
        let mut v: Vec<u64> = r.history.iter().map(|h| h.force_n_per_mm.to_bits()).collect();
        v.extend(f.points.position.iter().flat_map(|p| [p[0].to_bits(), p[1].to_bits()]));
        v
    };
    assert_eq!(runs[0].cost.iterations, runs[1].cost.iterations);
    assert!(bits(&runs[0]) == bits(&runs[1]), "the ECAP run differs between 1 and 2 threads");
    let solve = |n: usize| {
        pool(n).install(|| {
            let mesh = Mesh::rectangle([0.0, 0.0], 12.0, 24.0, 60, 140);
            let top = mesh.sets.top.clone();
            let bottom = mesh.sets.bottom.clone();
            let constrained: Vec<usize> = bottom
                .iter()
                .flat_map(|&n| [2 * n, 2 * n + 1])
                .chain(top.iter().map(|&n| 2 * n + 1))
                .collect();
            let nb = 2 * bottom.len();
            let mut s = Solver::new(model(mesh, copper(0.0), Element::Q4Fbar, constrained)).unwrap();
            assert!(s.free_dofs() >= ecap_fem::linear::PARALLEL_DOFS);
            let mut prescribed = vec![0.0; nb];
            prescribed.extend(top.iter().map(|_| -0.05));
            s.increment(&prescribed, 0.0, &newton(1e-8, 1.0)).unwrap();
            s.u.iter().map(|v| v.to_bits()).collect::<Vec<u64>>()
        })
    };
    assert!(solve(1) == solve(2), "the parallel LU differs between 1 and 2 threads");
}

/// psi = 45, H = 0: the mean force of the second half at or below Alkorta & Gil
/// Sevillano's upper bound `sigma_y0 W (2 cot((phi + psi)/2) + psi) / sqrt3` = 4,659 N/mm
/// plus 2 % (elasticity and transients), and piston work = plastic + elastic (+ kinetic,
/// zero in the quasi-static FEM) within 2 % of the piston work.
fn check_psi45_bound_and_energy(h: f64) {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let r = run_at(&case.scene, h, "psi45-bound");
    assert_eq!(r.status, Status::Completed, "{}", r.reason);
    let (phi, psi) = (90f64.to_radians(), 45f64.to_radians());
    let bound = 400.0 * 12.5 * (2.0 / (0.5 * (phi + psi)).tan() + psi) / 3f64.sqrt();
    let mean = r.summary().mean_force_n_per_mm.unwrap();
    assert!(mean <= 1.02 * bound, "h {h}: mean force {mean:.0} N/mm above the bound {bound:.0} + 2 %");
    let last = r.history.last().unwrap();
    let m = &case.scene.material;
    let we = ecap_compare::energy_balance::elastic_energy(
        r.final_frame().unwrap(),
        m.bulk_modulus(),
        m.shear_modulus(),
    );
    let gap = (last.external_work - last.plastic_work - we - last.kinetic) / last.external_work;
    assert!(
        gap.abs() < 0.02,
        "h {h}: energy balance off by {:.2} % ({last:?}, elastic {we:.0})",
        100.0 * gap
    );
}

/// The coarse version of the psi = 45 physics check (1 mm, full stroke): a coarse mesh is
/// stiffer, so the force bound is harder to meet there, and the energy balance is an
/// identity of the discrete system at any element size.
#[test]
fn fem_psi45_upper_bound_and_energy_balance_coarse() {
    check_psi45_bound_and_energy(1.0);
}

/// The psi = 45 physics check at 0.25 mm (issue #11, part 6).
#[test]
#[ignore = "0.25 mm full stroke: about 10 min on one core; run by `--example fem_ladder`"]
fn fem_psi45_upper_bound_and_energy_balance_quarter_mm() {
    check_psi45_bound_and_energy(0.25);
}

/// psi = 0, H = 0, frictionless sharp 90-degree die at 0.25 mm: the mean force of the
/// second half within 1.5 % of the slip-line 2k W = 5,774 N/mm (Segal), and the ABCD
/// strain within 2 % of the simple-shear value 2 / sqrt3 = 1.155.
#[test]
#[ignore = "0.25 mm full stroke: about 10 min on one core; run by `--example fem_ladder`"]
fn fem_psi0_slip_line_force_and_abcd_strain_quarter_mm() {
    let case = resolve_case("fagan2012-psi0").unwrap();
    let sc = &case.scene;
    let r = run_at(sc, 0.25, "psi0-slip-line");
    assert_eq!(r.status, Status::Completed, "{}", r.reason);
    let slip_line = 2.0 * 400.0 / 3f64.sqrt() * 12.5;
    let mean = r.summary().mean_force_n_per_mm.unwrap();
    assert!((mean / slip_line - 1.0).abs() < 0.015, "mean force {mean:.0} vs slip line {slip_line:.0} N/mm");
    let band = case.file.regions.abcd.unwrap();
    let e = ecap_compare::abcd::abcd_strain(r.final_frame().unwrap(), band, sc.billet_origin[1], &sc.die)
        .unwrap();
    let exact = 2.0 / 3f64.sqrt();
    assert!((e.mean / exact - 1.0).abs() < 0.02, "ABCD strain {:.4} vs {exact:.4}", e.mean);
}

/// `fem.increment_floor_mm` holds the largest increment at the floor where the element's
/// `increment_ratio` falls below it: psi = 45° at 2 mm elements (ratio 0.25: 0.5 mm
/// increments) takes at least the 40 increments of 1 mm the floor allows and fewer than the
/// 80 of 0.5 mm it would take without the floor (cut-backs come on top of either).
#[test]
fn increment_floor_sets_the_largest_increment() {
    let case = resolve_case("fagan2012-psi45").unwrap();
    let mut settings = case.fem_settings(ResolutionName::Coarse);
    settings.element_mm = 2.0;
    settings.increment_ratio = 0.25;
    let count = |floor: f64| {
        let mut s = settings.clone();
        s.increment_floor_mm = floor;
        let r = ecap_fem::run(&case.scene, &s, "floor", &Quiet).unwrap();
        assert_eq!(r.status, Status::Completed, "floor {floor}: {}", r.reason);
        r.cost.steps
    };
    let (none, floored) = (count(0.0), count(1.0));
    assert!(none >= 80, "without a floor: {none} increments");
    assert!((40..none).contains(&floored), "floor 1 mm: {floored} increments (without: {none})");
}
