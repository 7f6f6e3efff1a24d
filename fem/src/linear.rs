//! Sparse linear solves with faer for the Newton steps: the pattern and its symbolic
//! analyses are built once per mesh (from the element connectivity of the free dofs) and
//! reused for every Newton iteration, only the values are refilled.
//!
//! Two solvers share the pattern. The tangent of the finite-strain F-bar element is not
//! symmetric, so the direct solve is a partial-pivoting LU (COLAMD ordering), forced
//! supernodal and sequential below [`PARALLEL_DOFS`] unknowns (on 4–7k dofs 4x faster than
//! faer's parallel choice; at 24k dofs the parallel one is 1.6x faster, measured with
//! `examples/fem_linear.rs`). The ECAP run solves by GMRES ([`crate::gmres`]) instead,
//! preconditioned by the single-precision supernodal `LDLᵀ` of the symmetric part
//! `(A + Aᵀ)/2` on an AMD ordering (a fifth of the LU's cost at 24k dofs), built on first use.
//! It factorises sequentially: faer's parallel supernodal `LDLᵀ` was slower on two cores (24k
//! unknowns 25–37 against 17–19 ms, 97k 162 against 86 ms).

use crate::supernodal_solve::Supernodes;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::linalg::lu::{LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Par};

/// Unknowns from which the numeric LU runs on the rayon pool.
pub const PARALLEL_DOFS: usize = 16_000;

/// Square sparse matrix with a fixed pattern, its values refilled in place, and the
/// reusable symbolic LU factorisation with its numeric storage.
pub struct LinearSystem {
    matrix: SparseColMat<usize, f64>,
    /// The pattern's row indices in 32 bits, for the product GMRES takes every iteration
    /// (a third fewer bytes than faer's `usize` ones).
    rows: Vec<u32>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factored: bool,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    par: Par,
    /// Built on the first Krylov solve: LU-only models never pay for its analysis.
    preconditioner: Option<Preconditioner>,
    /// GMRES's vectors, reused by every solve.
    krylov: crate::gmres::Workspace,
}

/// `LDLᵀ` of the symmetric part `(A + Aᵀ)/2` on an AMD ordering of the (structurally
/// symmetric) pattern, in single precision: the preconditioner of [`crate::gmres`], whose
/// outer iteration and residual stay in double precision, so only its rate depends on the
/// factor's accuracy. Half the bytes in the triangular solves that dominate GMRES (24k dofs,
/// idle cores: 3.75 against 5.4 ms a GMRES iteration; the factorisation costs the same).
struct Preconditioner {
    /// Position of `(c, r)` for the entry `(r, c)` at each value position.
    transpose: Vec<usize>,
    /// Values of `(A + Aᵀ)/2` on the matrix's own pattern.
    symmetric: Vec<f32>,
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f32>,
    /// The factor's supernodes, for the solve of [`crate::supernodal_solve`].
    supernodes: Supernodes,
    /// The vector being preconditioned, in single precision.
    work: Vec<f32>,
    factored: bool,
    factor_mem: MemBuffer,
}

/// Why a solve failed.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{0}")]
pub struct SolveError(pub String);

impl LinearSystem {
    /// Builds the pattern from `(row, col)` pairs (duplicates merged) and analyses it.
    pub fn new(n: usize, pairs: &[(usize, usize)]) -> Result<Self, SolveError> {
        let trips: Vec<Triplet<usize, usize, f64>> =
            pairs.iter().map(|&(r, c)| Triplet::new(r, c, 0.0)).collect();
        let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trips)
            .map_err(|e| SolveError(format!("pattern: {e:?}")))?;
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_lu(matrix.symbolic(), params)
            .map_err(|e| SolveError(format!("symbolic LU: {e:?}")))?;
        let par = if n >= PARALLEL_DOFS { Par::rayon(0) } else { Par::Seq };
        let factor_mem =
            MemBuffer::try_new(symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default()))
                .map_err(|e| SolveError(format!("LU scratch: {e:?}")))?;
        let solve_mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|e| SolveError(format!("solve scratch: {e:?}")))?;
        let rows = matrix
            .row_idx()
            .iter()
            .map(|&r| u32::try_from(r))
            .collect::<Result<_, _>>()
            .map_err(|_| SolveError(format!("{n} unknowns exceed 32-bit row indices")))?;
        Ok(LinearSystem {
            matrix,
            rows,
            symbolic,
            numeric: NumericLu::new(),
            factored: false,
            factor_mem,
            solve_mem,
            par,
            preconditioner: None,
            krylov: Default::default(),
        })
    }

    /// Position of entry `(row, col)` in the value array (it must be in the pattern).
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let cp = self.matrix.col_ptr();
        let rows = &self.matrix.row_idx()[cp[col]..cp[col + 1]];
        rows.binary_search(&row).ok().map(|k| cp[col] + k)
    }

    /// The matrix with its current values.
    pub fn matrix(&self) -> faer::sparse::SparseColMatRef<'_, usize, f64> {
        self.matrix.as_ref()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.matrix.val().len()
    }

    /// The value array to refill.
    pub fn values_mut(&mut self) -> &mut [f64] {
        self.matrix.val_mut()
    }

    /// Numeric LU with the stored symbolic analysis.
    pub fn factorise(&mut self) -> Result<(), SolveError> {
        self.factored = false;
        self.symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                self.matrix.as_ref(),
                self.par,
                MemStack::new(&mut self.factor_mem),
                Default::default(),
            )
            .map_err(|e| SolveError(format!("numeric LU: {e:?}")))?;
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = b` in place with the last factorisation.
    pub fn solve(&mut self, b: &mut [f64]) -> Result<(), SolveError> {
        if !self.factored {
            return Err(SolveError("no factorisation".into()));
        }
        let mut x = Mat::<f64>::from_fn(b.len(), 1, |i, _| b[i]);
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        lu.solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, MemStack::new(&mut self.solve_mem));
        for (i, v) in b.iter_mut().enumerate() {
            *v = x[(i, 0)];
        }
        if b.iter().all(|v| v.is_finite()) { Ok(()) } else { Err(SolveError("non-finite solution".into())) }
    }
}

impl LinearSystem {
    /// `y = A x` with the current values.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        mul(&self.matrix, &self.rows, x, y);
    }

    /// Factorises the symmetric part of the current values (the preconditioner).
    pub fn factorise_preconditioner(&mut self) -> Result<(), SolveError> {
        let p = match &mut self.preconditioner {
            Some(p) => p,
            empty => empty.insert(Preconditioner::new(&self.matrix)?),
        };
        p.factorise(&self.matrix)
    }

    /// `v = P⁻¹ v` with the stored preconditioner factorisation (what each GMRES iteration
    /// applies once; for benchmarks).
    pub fn precondition(&mut self, v: &mut [f64]) -> Result<(), SolveError> {
        match self.preconditioner.as_mut().filter(|p| p.factored) {
            Some(p) => {
                p.apply(v);
                Ok(())
            }
            None => Err(SolveError("no preconditioner factorisation".into())),
        }
    }

    /// Whether a preconditioner factorisation is stored.
    pub fn has_preconditioner(&self) -> bool {
        self.preconditioner.as_ref().is_some_and(|p| p.factored)
    }

    /// Forgets the preconditioner's factorisation (the next Krylov solve refactorises it).
    pub fn drop_preconditioner(&mut self) {
        if let Some(p) = &mut self.preconditioner {
            p.factored = false;
        }
    }

    /// Solves `A x = b` by GMRES on the current values, preconditioned by the stored
    /// symmetric-part factorisation, to `|b - A x| <= rtol |b|`; returns the iterations.
    pub fn solve_krylov(
        &mut self,
        b: &[f64],
        x: &mut [f64],
        rtol: f64,
        max_iterations: usize,
    ) -> Result<usize, crate::gmres::NotConverged> {
        let Self { matrix, rows, preconditioner, krylov, .. } = self;
        let Some(preconditioner) = preconditioner.as_mut().filter(|p| p.factored) else {
            return Err(crate::gmres::NotConverged { relative_residual: f64::NAN, iterations: 0 });
        };
        let its = crate::gmres::solve(
            b,
            x,
            rtol,
            max_iterations,
            max_iterations,
            krylov,
            |v, y| mul(matrix, rows, v, y),
            |v| preconditioner.apply(v),
        )?;
        if x.iter().all(|v| v.is_finite()) {
            Ok(its)
        } else {
            Err(crate::gmres::NotConverged { relative_residual: f64::NAN, iterations: its })
        }
    }
}

/// `y = A x` for a column-major sparse matrix, `rows` its row indices.
fn mul(a: &SparseColMat<usize, f64>, rows: &[u32], x: &[f64], y: &mut [f64]) {
    y.fill(0.0);
    let (cp, v) = (a.col_ptr(), a.val());
    for (c, &xc) in x.iter().enumerate() {
        let col = cp[c]..cp[c + 1];
        for (&r, &a) in rows[col.clone()].iter().zip(&v[col]) {
            y[r as usize] += a * xc;
        }
    }
}

impl Preconditioner {
    fn new(matrix: &SparseColMat<usize, f64>) -> Result<Self, SolveError> {
        let n = matrix.ncols();
        let (cp, ri) = (matrix.col_ptr(), matrix.row_idx());
        let mut transpose = vec![0usize; ri.len()];
        for c in 0..n {
            for k in cp[c]..cp[c + 1] {
                let r = ri[k];
                let rows = &ri[cp[r]..cp[r + 1]];
                let t = rows
                    .binary_search(&c)
                    .map_err(|_| SolveError("the pattern is not structurally symmetric".into()))?;
                transpose[k] = cp[r] + t;
            }
        }
        let symbolic = factorize_symbolic_cholesky(
            matrix.symbolic(),
            faer::Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| SolveError(format!("symbolic LDLT: {e:?}")))?;
        let factor_mem =
            MemBuffer::try_new(symbolic.factorize_numeric_ldlt_scratch::<f32>(Par::Seq, Default::default()))
                .map_err(|e| SolveError(format!("LDLT scratch: {e:?}")))?;
        let supernodes = Supernodes::of(&symbolic, rayon::current_num_threads()).ok_or_else(|| {
            SolveError("the LDLT analysis is not supernodal on a fill-reducing ordering".into())
        })?;
        Ok(Preconditioner {
            transpose,
            symmetric: vec![0.0; ri.len()],
            values: vec![0.0; symbolic.len_val()],
            work: vec![0.0; n],
            supernodes,
            symbolic,
            factored: false,
            factor_mem,
        })
    }

    fn factorise(&mut self, matrix: &SparseColMat<usize, f64>) -> Result<(), SolveError> {
        self.factored = false;
        let a = matrix.val();
        for (k, s) in self.symmetric.iter_mut().enumerate() {
            *s = (0.5 * (a[k] + a[self.transpose[k]])) as f32;
        }
        self.symbolic
            .factorize_numeric_ldlt(
                &mut self.values,
                faer::sparse::SparseColMatRef::new(matrix.symbolic(), &self.symmetric),
                faer::Side::Lower,
                LdltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.factor_mem),
                Default::default(),
            )
            .map_err(|e| SolveError(format!("numeric LDLT: {e:?}")))?;
        if !self.values.iter().all(|v| v.is_finite()) {
            return Err(SolveError("non-finite LDLT factor".into()));
        }
        self.factored = true;
        Ok(())
    }

    fn apply(&mut self, v: &mut [f64]) {
        self.supernodes.solve(&self.values, v, &mut self.work);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A convection–diffusion operator on an `m x m` grid (5-point, non-symmetric) with a
    /// penalty of 1e6 times the diagonal on every seventh unknown, like a tangent with
    /// contact rows: the single-precision preconditioner must not cap GMRES's
    /// double-precision accuracy.
    #[test]
    fn single_precision_preconditioner_reaches_a_double_precision_residual() {
        let m = 40;
        let n = m * m;
        let id = |i: usize, j: usize| i * m + j;
        let mut entries = Vec::new();
        for i in 0..m {
            for j in 0..m {
                let r = id(i, j);
                let penalty = if (i + j) % 7 == 0 { 4e6 } else { 0.0 };
                entries.push((r, r, 4.0 + penalty));
                for (di, dj, c) in [(-1i64, 0i64, -1.3), (1, 0, -0.7), (0, -1, -1.1), (0, 1, -0.9)] {
                    let (a, b) = (i as i64 + di, j as i64 + dj);
                    if (0..m as i64).contains(&a) && (0..m as i64).contains(&b) {
                        entries.push((r, id(a as usize, b as usize), c));
                    }
                }
            }
        }
        let pairs: Vec<(usize, usize)> = entries.iter().flat_map(|&(r, c, _)| [(r, c), (c, r)]).collect();
        let mut sys = LinearSystem::new(n, &pairs).unwrap();
        for &(r, c, v) in &entries {
            let p = sys.position(r, c).unwrap();
            sys.values_mut()[p] += v;
        }
        let b: Vec<f64> = (0..n).map(|k| ((k * 37) % 11) as f64 - 5.0).collect();
        sys.factorise_preconditioner().unwrap();
        let mut x = vec![0.0; n];
        let its = sys.solve_krylov(&b, &mut x, 1e-12, 200).map_err(|e| format!("{e:?}")).unwrap();
        let mut ax = vec![0.0; n];
        sys.apply(&x, &mut ax);
        let res = ax.iter().zip(&b).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(res <= 1e-12 * bn, "relative residual {:.2e} after {its} iterations", res / bn);
        assert!(its <= 40, "{its} GMRES iterations on the single-precision preconditioner");
    }
}
