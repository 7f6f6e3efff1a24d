//! Cell-list neighbour search (counting sort by cell) into a fixed-stride half neighbour
//! list: each pair once, under its lower index (the symmetric pair pass adds it to both).
//!
//! Particles are binned into square cells of side `radius` (support 2h plus a skin);
//! a counting sort orders them by cell (stable in particle index, so the neighbour order
//! never depends on the thread count). Each particle then gathers, in parallel, the
//! particles of higher index in the 3 x 3 surrounding cells closer than `radius` into
//! fixed-stride slots, which are then packed into one contiguous list (the pair passes
//! stream through it, and padded slots defeat the prefetcher). Every buffer is allocated
//! once; a rebuild allocates only if the particle cloud spreads over more cells, or has
//! more pairs, than ever before.

use rayon::prelude::*;

/// Neighbours of higher index of every particle within `radius`, at most `stride` each.
#[derive(Debug)]
pub struct NeighbourList {
    radius: f64,
    stride: usize,
    /// Neighbour slots of the search, `stride` per particle; the first `count[a]` are valid.
    slots: Vec<u32>,
    /// Number of neighbours of each particle.
    count: Vec<u32>,
    /// The neighbours of all particles, packed: particle `a`'s are `packed[start[a]..start[a + 1]]`.
    packed: Vec<u32>,
    /// Where each particle's neighbours start in `packed` (one entry more than particles).
    start: Vec<u32>,
    /// One past each particle's highest neighbour (itself + 1 without neighbours): what a
    /// block of the pair pass reaches, read without touching the lists.
    top: Vec<u32>,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    /// Positions at the last rebuild (for the skin criterion).
    built_at: Vec<[f64; 2]>,
}

/// The list ran out of slots: some particle has more than `stride` neighbours above it.
#[derive(Debug, Clone, Copy)]
pub struct Overflow {
    /// The particle.
    pub particle: usize,
    /// Its neighbour count.
    pub neighbours: usize,
}

impl NeighbourList {
    /// A list for `n` particles, search radius `radius` (mm), at most `stride` neighbours each.
    pub fn new(n: usize, radius: f64, stride: usize) -> Self {
        NeighbourList {
            radius,
            stride,
            slots: vec![0; n * stride],
            count: vec![0; n],
            packed: Vec::new(),
            start: vec![0; n + 1],
            top: vec![0; n],
            cell_of: vec![0; n],
            cell_start: Vec::new(),
            sorted: vec![0; n],
            built_at: vec![[f64::INFINITY; 2]; n],
        }
    }

    /// Slots per particle.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// The neighbours of particle `a` with an index above `a`.
    #[inline(always)]
    pub fn of(&self, a: usize) -> &[u32] {
        &self.packed[self.start[a] as usize..self.start[a + 1] as usize]
    }

    /// Number of pairs of the particles `lo..end` (each under its lower index).
    pub fn pairs_of(&self, lo: usize, end: usize) -> usize {
        (self.start[end] - self.start[lo]) as usize
    }

    /// One past the highest particle that the pairs of particles `lo..end` reach (at least `end`).
    pub fn reach(&self, lo: usize, end: usize) -> usize {
        self.top[lo..end].iter().fold(end, |r, &t| r.max(t as usize))
    }

    /// Positions at the last rebuild, mm (the skin criterion measures displacements from them).
    pub fn built_at(&self) -> &[[f64; 2]] {
        &self.built_at
    }

    /// Rebuilds the list for positions `x`.
    pub fn rebuild(&mut self, x: &[[f64; 2]]) -> Result<(), Overflow> {
        let n = x.len();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in x {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let inv = 1.0 / self.radius;
        let nx = ((hi[0] - lo[0]) * inv) as usize + 1;
        let ny = ((hi[1] - lo[1]) * inv) as usize + 1;
        let cells = nx * ny;
        // Counting sort by cell, stable in particle index.
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        for (a, p) in x.iter().enumerate() {
            let cx = (((p[0] - lo[0]) * inv) as usize).min(nx - 1);
            let cy = (((p[1] - lo[1]) * inv) as usize).min(ny - 1);
            let c = cy * nx + cx;
            self.cell_of[a] = c as u32;
            self.cell_start[c + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        // Fill using cell_of as a cursor source: a temporary offset per cell.
        {
            let (start, sorted, cell_of) = (&mut self.cell_start, &mut self.sorted, &self.cell_of);
            for (a, &c) in cell_of.iter().enumerate().take(n) {
                let c = c as usize;
                sorted[start[c] as usize] = a as u32;
                start[c] += 1;
            }
            // Restore starts: shift right by one cell.
            for c in (1..=cells).rev() {
                start[c] = start[c - 1];
            }
            start[0] = 0;
        }
        let r2 = self.radius * self.radius;
        let stride = self.stride;
        let (cell_start, sorted, cell_of) = (&self.cell_start, &self.sorted, &self.cell_of);
        let overflow = self
            .slots
            .par_chunks_mut(stride)
            .zip(self.count.par_iter_mut())
            .zip(self.top.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .map(|(a, ((slots, count), top))| {
                let c = cell_of[a] as usize;
                let (cx, cy) = (c % nx, c / nx);
                let pa = x[a];
                let mut k = 0usize;
                let mut total = 0usize;
                for jy in cy.saturating_sub(1)..(cy + 2).min(ny) {
                    for jx in cx.saturating_sub(1)..(cx + 2).min(nx) {
                        let cj = jy * nx + jx;
                        for &b in &sorted[cell_start[cj] as usize..cell_start[cj + 1] as usize] {
                            let pb = x[b as usize];
                            let d2 = (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2);
                            if d2 < r2 && b as usize > a {
                                if k < stride {
                                    slots[k] = b;
                                    k += 1;
                                }
                                total += 1;
                            }
                        }
                    }
                }
                *count = k as u32;
                *top = slots[..k].iter().fold(a as u32 + 1, |t, &b| t.max(b + 1));
                if total > stride { Some(Overflow { particle: a, neighbours: total }) } else { None }
            })
            .reduce(|| None, |a, b| a.or(b));
        // Pack the slots (a copy of a few hundred kB, once a rebuild).
        self.packed.clear();
        self.start[0] = 0;
        for a in 0..n {
            self.packed.extend_from_slice(&self.slots[a * stride..a * stride + self.count[a] as usize]);
            self.start[a + 1] = self.packed.len() as u32;
        }
        self.built_at.copy_from_slice(x);
        match overflow {
            Some(o) => Err(o),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cell list finds exactly the pairs `b > a` a brute-force search finds.
    #[test]
    fn matches_brute_force() {
        let mut x = Vec::new();
        let mut s = 12345u64;
        for _ in 0..500 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let v = (s >> 11) as f64 / (1u64 << 53) as f64;
            x.push([10.0 * u - 3.0, 5.0 * v + 1.0]);
        }
        let radius = 0.8;
        let mut list = NeighbourList::new(x.len(), radius, 128);
        list.rebuild(&x).unwrap();
        for a in 0..x.len() {
            let mut got: Vec<u32> = list.of(a).to_vec();
            got.sort();
            let want: Vec<u32> = (0..x.len() as u32)
                .filter(|&b| {
                    let b = b as usize;
                    b > a && (x[a][0] - x[b][0]).powi(2) + (x[a][1] - x[b][1]).powi(2) < radius * radius
                })
                .collect();
            assert_eq!(got, want, "particle {a}");
        }
    }
}
