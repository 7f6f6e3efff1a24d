//! Times assembly, the GMRES preconditioner's solve and the sparse factorisations of the ECAP
//! tangent (release; the preconditioner on the rayon pool, `RAYON_NUM_THREADS=1` for one thread):
//! `cargo run --release -p ecap-fem --example fem_linear -- H`.

use ecap_fem::{Mesh, Model, Solver};
use ecap_scene::resolve_case;
use faer::sparse::linalg::lu::{LuSymbolicParams, factorize_symbolic_lu};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let h: f64 = std::env::args().nth(1).map_or(Ok(0.5), |s| s.parse())?;
    let case = resolve_case("fagan2012-psi45")?;
    let sc = &case.scene;
    let mesh = Mesh::billet(sc.billet_origin, sc.billet_width, sc.billet_length, h);
    let constrained = mesh.sets.top.iter().map(|&n| 2 * n + 1).collect();
    let model = Model {
        mesh,
        material: sc.material,
        element: ecap_scene::Element::Q4Fbar,
        constrained,
        obstacles: vec![Box::new(sc.die.clone())],
        penalty: 10.0 * sc.material.youngs_modulus / h,
        gap_tolerance: 1e-6 * h,
        loads: Vec::new(),
        vertices: Vec::new(),
    };
    let mut solver = Solver::new(model)?;
    let n = solver.free_dofs();
    let reps = 20;
    let t = Instant::now();
    for _ in 0..reps {
        solver.assemble_tangent()?;
    }
    println!("h {h}: {n} free dofs, assembly {:.3} ms", 1e3 * t.elapsed().as_secs_f64() / reps as f64);
    let lin = solver.assemble_tangent()?;
    println!("nnz {}", lin.nnz());
    let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
    lin.factorise_preconditioner()?;
    let t = Instant::now();
    for _ in 0..reps {
        lin.drop_preconditioner();
        lin.factorise_preconditioner()?;
    }
    println!(
        "GMRES preconditioner (f32 LDLT factorisation) {:.3} ms",
        1e3 * t.elapsed().as_secs_f64() / reps as f64
    );
    let mut x = b.clone();
    let t = Instant::now();
    for _ in 0..10 * reps {
        x.copy_from_slice(&b);
        lin.precondition(&mut x)?;
    }
    println!("GMRES preconditioner (f32 LDLT solve) {:.3} ms", 1e2 * t.elapsed().as_secs_f64() / reps as f64);
    let a = lin.matrix();
    let t = Instant::now();
    let sym = SymbolicLu::try_new(a.symbolic())?;
    println!("symbolic LU {:.3} ms", 1e3 * t.elapsed().as_secs_f64());
    let t = Instant::now();
    for _ in 0..reps {
        let _ = Lu::try_new_with_symbolic(sym.clone(), a)?;
    }
    println!("numeric LU (default) {:.3} ms", 1e3 * t.elapsed().as_secs_f64() / reps as f64);
    for (name, thr) in [
        ("supernodal", faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL),
        ("simplicial", faer::sparse::linalg::SupernodalThreshold::FORCE_SIMPLICIAL),
    ] {
        let params = LuSymbolicParams { supernodal_flop_ratio_threshold: thr, ..Default::default() };
        let s = factorize_symbolic_lu(a.symbolic(), params)?;
        let mut num = faer::sparse::linalg::lu::NumericLu::new();
        let par = faer::get_global_parallelism();
        let mut mem =
            faer::dyn_stack::MemBuffer::new(s.factorize_numeric_lu_scratch::<f64>(par, Default::default()));
        let t = Instant::now();
        for _ in 0..reps {
            s.factorize_numeric_lu(
                &mut num,
                a,
                par,
                faer::dyn_stack::MemStack::new(&mut mem),
                Default::default(),
            )?;
        }
        println!("numeric LU {name} {:.3} ms", 1e3 * t.elapsed().as_secs_f64() / reps as f64);
        let t = Instant::now();
        for _ in 0..reps {
            s.factorize_numeric_lu(
                &mut num,
                a,
                faer::Par::Seq,
                faer::dyn_stack::MemStack::new(&mut mem),
                Default::default(),
            )?;
        }
        println!("numeric LU {name} sequential {:.3} ms", 1e3 * t.elapsed().as_secs_f64() / reps as f64);
    }
    {
        use faer::sparse::linalg::cholesky::{
            CholeskySymbolicParams, LdltRef, SymmetricOrdering, factorize_symbolic_cholesky,
        };
        let nrows = a.nrows();
        let b: Vec<f64> = (0..nrows).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
        let mut y = vec![0.0; nrows];
        let t = Instant::now();
        for _ in 0..reps {
            lin.apply(&b, &mut y);
        }
        println!("matvec {:.3} ms", 1e3 * t.elapsed().as_secs_f64() / reps as f64);
        for (name, thr) in [
            ("default", faer::sparse::linalg::SupernodalThreshold::AUTO),
            ("supernodal", faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL),
            ("simplicial", faer::sparse::linalg::SupernodalThreshold::FORCE_SIMPLICIAL),
        ] {
            let params =
                CholeskySymbolicParams { supernodal_flop_ratio_threshold: thr, ..Default::default() };
            let sym =
                factorize_symbolic_cholesky(a.symbolic(), faer::Side::Lower, SymmetricOrdering::Amd, params)?;
            println!("LDLT {name}: nnz(L) {}", sym.len_val());
            macro_rules! time_ldlt {
                ($t:ty) => {{
                    let af: Vec<$t> = a.val().iter().map(|&v| v as $t).collect();
                    let am = faer::sparse::SparseColMatRef::<usize, $t>::new(a.symbolic(), &af);
                    let mut lv = vec![0.0 as $t; sym.len_val()];
                    let mut mem = faer::dyn_stack::MemBuffer::new(
                        sym.factorize_numeric_ldlt_scratch::<$t>(faer::Par::Seq, Default::default()),
                    );
                    let t = Instant::now();
                    for _ in 0..reps {
                        let _ = sym.factorize_numeric_ldlt(
                            &mut lv,
                            am,
                            faer::Side::Lower,
                            faer::linalg::cholesky::ldlt::factor::LdltRegularization::default(),
                            faer::Par::Seq,
                            faer::dyn_stack::MemStack::new(&mut mem),
                            Default::default(),
                        );
                    }
                    let tf = 1e3 * t.elapsed().as_secs_f64() / reps as f64;
                    let mut smem =
                        faer::dyn_stack::MemBuffer::new(sym.solve_in_place_scratch::<$t>(1, faer::Par::Seq));
                    let mut x: Vec<$t> = b.iter().map(|&v| v as $t).collect();
                    let t = Instant::now();
                    for _ in 0..reps {
                        let xm = faer::MatMut::from_column_major_slice_mut(&mut x, nrows, 1);
                        LdltRef::new(&sym, &lv).solve_in_place_with_conj(
                            faer::Conj::No,
                            xm,
                            faer::Par::Seq,
                            faer::dyn_stack::MemStack::new(&mut smem),
                        );
                    }
                    let ts = 1e3 * t.elapsed().as_secs_f64() / reps as f64;
                    println!("  {}: numeric {tf:.3} ms, solve {ts:.3} ms", stringify!($t));
                }};
            }
            time_ldlt!(f64);
            time_ldlt!(f32);
        }
    }
    Ok(())
}
