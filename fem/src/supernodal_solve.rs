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
use rayon::prelude::*;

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
    /// Disjoint subtrees of the elimination tree, in index order, solved side by side.
    subtrees: Vec<Subtree>,
    /// `x` as the backward sweep's subtrees read it outside themselves.
    snapshot: Vec<f32>,
}

/// A subtree of the supernodal elimination tree: the supernodes `lo..hi` (a postorder
/// numbers a subtree contiguously) and so the columns `col_lo..col_hi`, which no other
/// supernode of the sweep's parallel phase touches.
///
/// Its forward sweep keeps its updates of rows outside it, in order, and adds them when the
/// serial sweep reaches its place; the backward sweep solves it after every supernode above
/// it. Each `x` entry thereby gets the operations of the serial sweep in the serial order:
/// the result is bitwise the serial one, whatever the number of threads.
#[derive(Debug)]
struct Subtree {
    lo: usize,
    hi: usize,
    col_lo: usize,
    col_hi: usize,
    local: Vec<f32>,
    outside: Vec<(u32, f32)>,
}

impl Supernodes {
    /// The structure of `symbolic`; `None` unless it is supernodal with a fill-reducing
    /// ordering, or too large for 32-bit offsets. `threads` sets how many subtrees the
    /// elimination tree is cut into (1: none).
    pub fn of(symbolic: &SymbolicCholesky<usize>, threads: usize) -> Option<Supernodes> {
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
        for s in 0..sn.n_supernodes() {
            let rows = &sn.row_idx()[row_ptr[s]..][..counts[s]];
            nodes.push([begin[s] as u32, (end[s] - begin[s]) as u32, vals[s] as u32, pattern.len() as u32]);
            pattern.extend(rows.iter().map(|&r| r as u32));
        }
        nodes.push([symbolic.nrows() as u32, 0, vals[sn.n_supernodes()] as u32, pattern.len() as u32]);
        let rows_of = |s: usize| (nodes[s][1] + nodes[s + 1][3] - nodes[s][3]) as usize;
        let widest = (0..sn.n_supernodes()).map(rows_of).max().unwrap_or(0);
        let subtrees = cut(&nodes, &pattern, threads)
            .into_iter()
            .map(|(lo, hi)| Subtree {
                lo,
                hi,
                col_lo: nodes[lo][0] as usize,
                col_hi: nodes[hi][0] as usize,
                local: vec![0.0; (lo..hi).map(rows_of).max().unwrap_or(0)],
                outside: Vec::new(),
            })
            .collect();
        Some(Supernodes {
            forward: narrow(fwd),
            inverse: narrow(inv),
            nodes,
            pattern,
            local: vec![0.0; widest],
            subtrees,
            snapshot: vec![0.0; symbolic.nrows()],
        })
    }

    /// `v = A⁻¹ v` with the factor values `l` (in faer's supernodal layout), through the
    /// single-precision work vector `x`.
    pub fn solve(&mut self, l: &[f32], v: &mut [f64], x: &mut [f32]) {
        let Supernodes { forward, inverse, nodes, pattern, local, subtrees, snapshot } = self;
        let (nodes, pattern) = (&*nodes, &*pattern);
        for (x, &f) in x.iter_mut().zip(forward.iter()) {
            *x = v[f as usize] as f32;
        }
        // Forward: the subtrees side by side, then the supernodes above them in order, each
        // subtree's updates of the rows outside it added at its place.
        split(x, subtrees).into_par_iter().zip(subtrees.par_iter_mut()).for_each(|(xt, t)| {
            let Subtree { lo, hi, col_lo, local, outside, .. } = t;
            outside.clear();
            for s in *lo..*hi {
                forward_node(node(&nodes[s..], pattern, l), local, xt, *col_lo, |r, d| outside.push((r, d)));
            }
        });
        let mut s = 0;
        let mut next = subtrees.iter().peekable();
        while s + 1 < nodes.len() {
            match next.next_if(|t| t.lo == s) {
                Some(t) => {
                    for &(r, d) in &t.outside {
                        x[r as usize] += d;
                    }
                    s = t.hi;
                }
                None => {
                    forward_node(node(&nodes[s..], pattern, l), local, x, 0, |_, _| unreachable!());
                    s += 1;
                }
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
        // Backward: the supernodes above the subtrees from the last, then the subtrees side
        // by side (each reads only itself and what is above it).
        let mut s = nodes.len() - 1;
        let mut prev = subtrees.iter().rev().peekable();
        while s > 0 {
            match prev.next_if(|t| t.hi == s) {
                Some(t) => s = t.lo,
                None => {
                    s -= 1;
                    backward_node(node(&nodes[s..], pattern, l), local, x, 0, |_| unreachable!());
                }
            }
        }
        if !subtrees.is_empty() {
            snapshot.copy_from_slice(x);
            let above = &*snapshot;
            split(x, subtrees).into_par_iter().zip(subtrees.par_iter_mut()).for_each(|(xt, t)| {
                for s in (t.lo..t.hi).rev() {
                    backward_node(node(&nodes[s..], pattern, l), &mut t.local, xt, t.col_lo, |r| above[r]);
                }
            });
        }
        for (v, &i) in v.iter_mut().zip(inverse.iter()) {
            *v = f64::from(x[i as usize]);
        }
    }
}

/// The supernode opening `w` (a window of [`Supernodes::nodes`]): its first column, its
/// number of columns, its pattern and its block of the factor values `l`.
#[inline(always)]
fn node<'a>(w: &[[u32; 4]], pattern: &'a [u32], l: &'a [f32]) -> (usize, usize, &'a [u32], &'a [f32]) {
    let ([start, c, val, pat], [_, _, val_end, pat_end]) = (w[0], w[1]);
    (start as usize, c as usize, &pattern[pat as usize..pat_end as usize], &l[val as usize..val_end as usize])
}

/// The forward sweep of one supernode on `x`, the columns from `base` on: `x_s = L_ss⁻¹ x_s`,
/// then `x_p -= L_ps x_s`, the rows of the pattern past `x` going to `outside` instead.
#[inline(always)]
fn forward_node(
    (start, c, pat, block): (usize, usize, &[u32], &[f32]),
    local: &mut [f32],
    x: &mut [f32],
    base: usize,
    mut outside: impl FnMut(u32, f32),
) {
    let r = c + pat.len();
    let (xs, s0) = (&mut local[..r], start - base);
    xs[..c].copy_from_slice(&x[s0..s0 + c]);
    xs[c..].fill(0.0);
    for j in 0..c {
        let xj = xs[j];
        for (a, &lij) in xs[j + 1..].iter_mut().zip(&block[j * r + j + 1..(j + 1) * r]) {
            *a -= lij * xj;
        }
    }
    x[s0..s0 + c].copy_from_slice(&xs[..c]);
    let end = base + x.len();
    for (&row, &d) in pat.iter().zip(&xs[c..]) {
        if (row as usize) < end {
            x[row as usize - base] += d;
        } else {
            outside(row, d);
        }
    }
}

/// The backward sweep of one supernode on `x`, the columns from `base` on:
/// `x_j -= sum_{i > j} L_ij x_i` from the last column, the rows of the pattern past `x`
/// read from `outside`.
#[inline(always)]
fn backward_node(
    (start, c, pat, block): (usize, usize, &[u32], &[f32]),
    local: &mut [f32],
    x: &mut [f32],
    base: usize,
    outside: impl Fn(usize) -> f32,
) {
    let r = c + pat.len();
    let (xs, s0) = (&mut local[..r], start - base);
    let end = base + x.len();
    xs[..c].copy_from_slice(&x[s0..s0 + c]);
    for (d, &row) in xs[c..].iter_mut().zip(pat) {
        *d = if (row as usize) < end { x[row as usize - base] } else { outside(row as usize) };
    }
    for j in (0..c).rev() {
        let (head, tail) = xs.split_at_mut(j + 1);
        head[j] -= dot(&block[j * r + j + 1..(j + 1) * r], tail);
    }
    x[s0..s0 + c].copy_from_slice(&xs[..c]);
}

/// The columns of each subtree, as disjoint mutable parts of `x`.
fn split<'a>(mut x: &'a mut [f32], subtrees: &[Subtree]) -> Vec<&'a mut [f32]> {
    let mut parts = Vec::with_capacity(subtrees.len());
    let mut at = 0;
    for t in subtrees {
        let (_, rest) = std::mem::take(&mut x).split_at_mut(t.col_lo - at);
        let (part, rest) = rest.split_at_mut(t.col_hi - t.col_lo);
        parts.push(part);
        x = rest;
        at = t.col_hi;
    }
    parts
}

/// Disjoint subtrees `lo..hi` of the supernodal elimination tree (in index order) to solve
/// on `threads` threads: from the roots, the heaviest subtree (by factor entries) is split
/// into its children, its root joining the serial part, as long as that lowers the serial
/// part plus the longest thread's share (greedy, largest first). Empty for one thread or a
/// numbering that is not a postorder.
fn cut(nodes: &[[u32; 4]], pattern: &[u32], threads: usize) -> Vec<(usize, usize)> {
    let ns = nodes.len() - 1;
    if threads < 2 || ns < 2 {
        return Vec::new();
    }
    let mut of_col = vec![0usize; nodes[ns][0] as usize];
    for s in 0..ns {
        of_col[nodes[s][0] as usize..nodes[s + 1][0] as usize].fill(s);
    }
    let parent: Vec<Option<usize>> = (0..ns)
        .map(|s| {
            pattern[nodes[s][3] as usize..nodes[s + 1][3] as usize].iter().min().map(|&r| of_col[r as usize])
        })
        .collect();
    let mut work: Vec<f64> = (0..ns)
        .map(|s| f64::from(nodes[s][1]) * f64::from(nodes[s][1] + nodes[s + 1][3] - nodes[s][3]))
        .collect();
    let (mut first, mut children) = ((0..ns).collect::<Vec<_>>(), vec![Vec::new(); ns]);
    let mut size = vec![1usize; ns];
    for s in 0..ns {
        if let Some(p) = parent[s] {
            if p <= s {
                return Vec::new();
            }
            children[p].push(s);
            first[p] = first[p].min(first[s]);
            size[p] += size[s];
            work[p] += work[s];
        }
    }
    if (0..ns).any(|s| first[s] + size[s] != s + 1) {
        return Vec::new();
    }
    let own = |s: usize| f64::from(nodes[s][1]) * f64::from(nodes[s][1] + nodes[s + 1][3] - nodes[s][3]);
    let makespan = |set: &[usize]| {
        let mut w: Vec<f64> = set.iter().map(|&s| work[s]).collect();
        w.sort_by(|a, b| b.total_cmp(a));
        let mut load = vec![0.0f64; threads];
        for x in w {
            let k = (0..threads).min_by(|&i, &j| load[i].total_cmp(&load[j])).unwrap_or(0);
            load[k] += x;
        }
        load.into_iter().fold(0.0, f64::max)
    };
    let mut set: Vec<usize> = (0..ns).filter(|&s| parent[s].is_none()).collect();
    let mut serial = 0.0;
    let mut best = (makespan(&set), set.clone());
    for _ in 0..4 * ns.min(256) {
        let Some(k) = (0..set.len())
            .filter(|&k| !children[set[k]].is_empty())
            .max_by(|&i, &j| work[set[i]].total_cmp(&work[set[j]]))
        else {
            break;
        };
        let s = set.swap_remove(k);
        serial += own(s);
        set.extend(&children[s]);
        let cost = serial + makespan(&set);
        if cost < best.0 {
            best = (cost, set.clone());
        }
    }
    let mut cut: Vec<(usize, usize)> = best.1.iter().map(|&s| (first[s], s + 1)).collect();
    cut.sort_unstable();
    if cut.len() < 2 { Vec::new() } else { cut }
}

/// `a · b` in eight partial sums (so that it vectorises).
#[inline(always)]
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
        let mut sn = Supernodes::of(&symbolic, 1).expect("supernodal with an ordering");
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

        // Cut into subtrees for 2, 3 and 8 threads and solved on pools of 1 to 3 threads:
        // bitwise the serial sweep.
        for (cut_for, pool) in [(2, 2), (3, 3), (8, 2), (2, 1)] {
            let mut par = Supernodes::of(&symbolic, cut_for).unwrap();
            assert!(par.subtrees.len() >= 2, "{cut_for} threads: {} subtrees", par.subtrees.len());
            let inside: usize = par.subtrees.iter().map(|t| t.hi - t.lo).sum();
            assert!(inside * 2 > par.nodes.len(), "most supernodes lie in the subtrees");
            let mut got = b.clone();
            rayon::ThreadPoolBuilder::new()
                .num_threads(pool)
                .build()
                .unwrap()
                .install(|| par.solve(&values, &mut got, &mut vec![0.0; n]));
            assert!(
                got.iter().zip(&ours).all(|(g, o)| g.to_bits() == o.to_bits()),
                "cut for {cut_for}, pool {pool}"
            );
        }
    }
}
