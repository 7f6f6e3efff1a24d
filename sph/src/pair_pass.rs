//! The symmetric pair pass: every neighbour pair evaluated once and added to both
//! particles, with a reduction whose order, and so whose result, does not depend on the
//! thread count.
//!
//! Blocks of [`BLOCK`] particles sum their pairs `(a, b)`, `a` in the block and `b > a`,
//! into private buffers in parallel; every particle then adds the buffers that reach it in
//! block order (a fixed-order reduction). The sums are generic: the rates of the
//! predictor–corrector ([`crate::rates`]) and the two passes of the Störmer–Verlet scheme
//! ([`crate::verlet`]) each bring their own.

use rayon::prelude::*;
use std::ops::AddAssign;

/// Particles per block of the symmetric pair pass: fixed, so the order of every sum, and
/// the result, does not depend on the thread count.
pub(crate) const BLOCK: usize = 256;

/// One block's share of the symmetric pass: the sums its pairs add to the particles
/// `lo..hi`.
#[derive(Debug, Default)]
struct Block<S> {
    lo: usize,
    hi: usize,
    sums: Vec<S>,
}

/// Work buffers of the symmetric pair pass with sums `S`, kept between passes.
#[derive(Debug)]
pub(crate) struct PairBuffers<S> {
    blocks: Vec<Block<S>>,
    /// Per block j, the first block whose range reaches into block j.
    first: Vec<usize>,
}

impl<S> Default for PairBuffers<S> {
    fn default() -> Self {
        PairBuffers { blocks: Vec::new(), first: Vec::new() }
    }
}

impl<S: Copy + Default + AddAssign + Send + Sync> PairBuffers<S> {
    /// The number of blocks of `n` particles (the length of the `extra` of [`Self::sweep`]).
    pub fn blocks_of(n: usize) -> usize {
        n.div_ceil(BLOCK)
    }

    /// Sums the pairs of `n` particles block by block in parallel: block `k` covers the
    /// particles `lo..end`, its pairs reach particles below `reach(lo, end, &extra[k])`,
    /// and `body(lo, end, sums, &mut extra[k])` adds them to `sums` (indexed from `lo`).
    /// Then [`Self::total`] gives each particle's sum.
    pub fn sweep<E, R, B>(&mut self, n: usize, extra: &mut [E], reach: R, body: B)
    where
        E: Send,
        R: Fn(usize, usize, &E) -> usize + Sync,
        B: Fn(usize, usize, &mut [S], &mut E) + Sync,
    {
        let nb = Self::blocks_of(n);
        assert_eq!(extra.len(), nb, "one extra per block");
        self.blocks.resize_with(nb, Block::default);
        self.blocks.par_iter_mut().zip(extra.par_iter_mut()).enumerate().for_each(|(k, (blk, e))| {
            let (lo, end) = (k * BLOCK, ((k + 1) * BLOCK).min(n));
            let hi = reach(lo, end, e).max(end);
            blk.lo = lo;
            blk.hi = hi;
            blk.sums.clear();
            blk.sums.resize(hi - lo, S::default());
            body(lo, end, &mut blk.sums, e);
        });
        self.first.clear();
        let blocks = &self.blocks;
        self.first.extend((0..nb).map(|j| (0..=j).find(|&k| blocks[k].hi > j * BLOCK).unwrap_or(j)));
    }

    /// Particle `i`'s sum after [`Self::sweep`]: the buffers that reach it, in block order.
    #[inline(always)]
    pub fn total(&self, i: usize) -> S {
        let j = i / BLOCK;
        let mut sum = S::default();
        for blk in &self.blocks[self.first[j]..=j] {
            if i < blk.hi {
                sum += blk.sums[i - blk.lo];
            }
        }
        sum
    }
}
