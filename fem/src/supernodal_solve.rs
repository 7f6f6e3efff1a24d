//! The single-precision `LDLᵀ` solve of the GMRES preconditioner, on faer's supernodal
//! factor, for one right-hand side: `x = P⁻¹ L⁻ᵀ D⁻¹ L⁻¹ P b`.
//!
//! Supernode `s` holds the columns `start..start + c` of `L` as one dense column-major block
//! of `c + p` rows: the unit lower triangle (its diagonal is `D`) over the `p` rows of its
//! pattern. Per supernode, with `x_s = x[start..start + c]` and `x_p` the pattern's entries:
//! - forward: `x_s = L_ss⁻¹ x_s`, `x_p -= L_ps x_s` (column by column, `axpy`);
//! - backward (reverse order): `x_s = L_ssᵀ⁻¹ (x_s - L_psᵀ x_p)` (column by column, a dot).
//!
//! faer's own solve does the same through its general dense kernels, whose dispatch costs
//! more than the arithmetic on the many small supernodes of a 2D mesh; these loops read
//! each column once, contiguously, and run at memory speed.

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

/// The supernodal structure of one factor, in the compact form the solve reads.
#[derive(Debug)]
pub(crate) struct Supernodes {
    /// The symmetric ordering: `P b` is `b[forward[i]]`, `P⁻¹ x` is `x[inverse[i]]`.
    forward: Vec<u32>,
    inverse: Vec<u32>,
    /// Per supernode `[first column, columns, first value, first pattern entry]`, one past
    /// the last supernode closing the value and pattern ranges.
    nodes: Vec<[u32; 4]>,
    /// The rows below each supernode's diagonal block.
    pattern: Vec<u32>,
    /// One supernode's rows (`c + p`), gathered.
    local: Vec<f32>,
}

impl Supernodes {
    /// The structure of `symbolic`; `None` unless it is supernodal with a fill-reducing
    /// ordering, or too large for 32-bit offsets.
    pub fn of(symbolic: &SymbolicCholesky<usize>) -> Option<Supernodes> {
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { return None };
        let perm = symbolic.perm()?;
        if symbolic.len_val() > u32::MAX as usize {
            return None;
        }
        let (fwd, inv) = perm.arrays();
        let narrow = |v: &[usize]| v.iter().map(|&i| i as u32).collect();
        let (begin, end, vals) = (sn.supernode_begin(), sn.supernode_end(), sn.col_ptr_for_val());
        let (row_ptr, counts) = (sn.col_ptr_for_row_idx(), sn.nnz_per_super());
        let mut pattern = Vec::new();
        let mut nodes = Vec::with_capacity(sn.n_supernodes() + 1);
        let mut widest = 0;
        for s in 0..sn.n_supernodes() {
            let rows = &sn.row_idx()[row_ptr[s]..][..counts[s]];
            nodes.push([begin[s] as u32, (end[s] - begin[s]) as u32, vals[s] as u32, pattern.len() as u32]);
            widest = widest.max(end[s] - begin[s] + rows.len());
            pattern.extend(rows.iter().map(|&r| r as u32));
        }
        nodes.push([symbolic.nrows() as u32, 0, vals[sn.n_supernodes()] as u32, pattern.len() as u32]);
        Some(Supernodes {
            forward: narrow(fwd),
            inverse: narrow(inv),
            nodes,
            pattern,
            local: vec![0.0; widest],
        })
    }

    /// `v = A⁻¹ v` with the factor values `l` (in faer's supernodal layout), through the
    /// single-precision work vector `x`.
    pub fn solve(&mut self, l: &[f32], v: &mut [f64], x: &mut [f32]) {
        let Supernodes { forward, inverse, nodes, pattern, local } = self;
        for (x, &f) in x.iter_mut().zip(forward.iter()) {
            *x = v[f as usize] as f32;
        }
        for w in nodes.windows(2) {
            let (start, c, pat, block) = node(w, pattern, l);
            let r = c + pat.len();
            let xs = &mut local[..r];
            xs[..c].copy_from_slice(&x[start..start + c]);
            xs[c..].fill(0.0);
            // Forward: x_s = L_ss⁻¹ x_s, then the pattern rows gather -L_ps x_s.
            for j in 0..c {
                let xj = xs[j];
                for (a, &lij) in xs[j + 1..].iter_mut().zip(&block[j * r + j + 1..(j + 1) * r]) {
                    *a -= lij * xj;
                }
            }
            x[start..start + c].copy_from_slice(&xs[..c]);
            for (&row, &d) in pat.iter().zip(&xs[c..]) {
                x[row as usize] += d;
            }
        }
        for w in nodes.windows(2) {
            let (start, c, pat, block) = node(w, pattern, l);
            let r = c + pat.len();
            // The diagonal: x_s = D_s⁻¹ x_s.
            for j in 0..c {
                x[start + j] *= block[j * r + j].recip();
            }
        }
        for w in nodes.windows(2).rev() {
            let (start, c, pat, block) = node(w, pattern, l);
            let r = c + pat.len();
            let xs = &mut local[..r];
            xs[..c].copy_from_slice(&x[start..start + c]);
            for (d, &row) in xs[c..].iter_mut().zip(pat) {
                *d = x[row as usize];
            }
            // Backward: x_j -= sum_{i > j} L_ij x_i, the columns of the block from the last.
            for j in (0..c).rev() {
                let (head, tail) = xs.split_at_mut(j + 1);
                head[j] -= dot(&block[j * r + j + 1..(j + 1) * r], tail);
            }
            x[start..start + c].copy_from_slice(&xs[..c]);
        }
        for (v, &i) in v.iter_mut().zip(inverse.iter()) {
            *v = f64::from(x[i as usize]);
        }
    }
}

/// The supernode opening the window `w` of [`Supernodes::nodes`]: its first column, its
/// number of columns, its pattern and its block of the factor values `l`.
#[inline(always)]
fn node<'a>(w: &[[u32; 4]], pattern: &'a [u32], l: &'a [f32]) -> (usize, usize, &'a [u32], &'a [f32]) {
    let ([start, c, val, pat], [_, _, val_end, pat_end]) = (w[0], w[1]);
    (start as usize, c as usize, &pattern[pat as usize..pat_end as usize], &l[val as usize..val_end as usize])
}

/// `a · b` in eight partial sums (so that it vectorises).
#[inline]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::linalg::cholesky::{
        CholeskySymbolicParams, LdltRef, SymmetricOrdering, factorize_symbolic_cholesky,
    };
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{Conj, Par};

    /// On the 2D Q4-like pattern of an `m x m` node grid with two unknowns a node (a
    /// symmetric positive definite operator with random couplings), the solve gives faer's
    /// supernodal `LDLᵀ` solve to single-precision round-off, and inverts the operator.
    #[test]
    fn solves_as_faer_does() {
        let m = 30;
        let n = 2 * m * m;
        let mut seed = 7u64;
        let mut u = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut entries = Vec::new();
        for i in 0..m {
            for j in 0..m {
                for (di, dj) in [(0, 1), (1, 0), (1, 1), (1, -1i64)] {
                    let (a, b) = (i as i64 + di, j as i64 + dj);
                    if a < m as i64 && (0..m as i64).contains(&b) {
                        for (p, q) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                            let (r, c) = (2 * (i * m + j) + p, 2 * (a as usize * m + b as usize) + q);
                            let v = -0.5 + 0.3 * u();
                            entries.extend([(r, c, v), (c, r, v), (r, r, 1.1), (c, c, 1.1)]);
                        }
                    }
                }
            }
        }
        let trips: Vec<_> = entries.iter().map(|&(r, c, v)| Triplet::new(r, c, v as f32)).collect();
        let a = SparseColMat::<usize, f32>::try_new_from_triplets(n, n, &trips).unwrap();
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            faer::Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .unwrap();
        let mut values = vec![0.0f32; symbolic.len_val()];
        let mut mem =
            MemBuffer::new(symbolic.factorize_numeric_ldlt_scratch::<f32>(Par::Seq, Default::default()));
        symbolic
            .factorize_numeric_ldlt(
                &mut values,
                a.as_ref(),
                faer::Side::Lower,
                LdltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .unwrap();
        let mut sn = Supernodes::of(&symbolic).expect("supernodal with an ordering");
        assert!(sn.nodes.windows(2).any(|w| w[0][1] > 4), "some supernodes are wide");

        let b: Vec<f64> = (0..n).map(|_| u()).collect();
        let mut ours = b.clone();
        sn.solve(&values, &mut ours, &mut vec![0.0; n]);
        let mut theirs: Vec<f32> = b.iter().map(|&v| v as f32).collect();
        let mut smem = MemBuffer::new(symbolic.solve_in_place_scratch::<f32>(1, Par::Seq));
        LdltRef::new(&symbolic, &values).solve_in_place_with_conj(
            Conj::No,
            faer::MatMut::from_column_major_slice_mut(&mut theirs, n, 1),
            Par::Seq,
            MemStack::new(&mut smem),
        );
        let scale = ours.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, (&o, &t)) in ours.iter().zip(&theirs).enumerate() {
            assert!((o - f64::from(t)).abs() <= 1e-4 * scale, "entry {i}: {o} against faer's {t}");
        }
        // A x = b to the factor's single precision.
        let mut ax = vec![0.0f64; n];
        let (cp, ri, av) = (a.col_ptr(), a.row_idx(), a.val());
        for c in 0..n {
            for k in cp[c]..cp[c + 1] {
                ax[ri[k]] += f64::from(av[k]) * ours[c];
            }
        }
        let res = ax.iter().zip(&b).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(res <= 1e-4 * bn, "relative residual {:.2e}", res / bn);
    }
}
