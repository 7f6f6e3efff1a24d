//! Sparse linear solves with faer: the pattern and the symbolic LU are built once per mesh
//! (from the element connectivity of the free dofs) and reused for every Newton iteration.
//!
//! The tangent of the finite-strain F-bar element is not symmetric, so this is a partial-
//! pivoting LU (COLAMD ordering). It is forced supernodal, and run sequentially below
//! [`PARALLEL_DOFS`] unknowns: on the 4–7k dof meshes that is 4x faster than faer's
//! default parallel choice, at 24k dofs the parallel factorisation is 1.6x faster than the
//! sequential one (measured with `examples/fem_linear.rs`). The numeric storage and
//! scratch are reused.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::lu::{LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Par};

/// Unknowns from which the numeric LU runs on the rayon pool.
pub const PARALLEL_DOFS: usize = 16_000;

/// Square sparse matrix with a fixed pattern, its values refilled in place, and the
/// reusable symbolic LU factorisation with its numeric storage.
pub struct LinearSystem {
    matrix: SparseColMat<usize, f64>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factored: bool,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    par: Par,
}

/// Why a solve failed.
#[derive(Debug, Clone)]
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
        Ok(LinearSystem {
            matrix,
            symbolic,
            numeric: NumericLu::new(),
            factored: false,
            factor_mem,
            solve_mem,
            par,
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
