//! The body: particles of equal area on a square-ish grid — a rectangle (the billet) or
//! the grid points inside an annulus (the colliding rings).

use ecap_scene::Vec2;

/// A rectangular block of `nx x ny` particles filling `origin + [0, width] x [0, height]`.
///
/// The cell is `width/nx x height/ny`, with `nx = round(width/dx)` and likewise `ny`, so
/// the particles fill the rectangle exactly and the cell is within half a cell of `dx`
/// per side. Particles are numbered row by row from the lower-left corner, so the first
/// row is the lower (leading) face.
#[derive(Clone, Debug)]
pub struct Body {
    /// Lower-left corner, mm.
    pub origin: Vec2,
    /// Particles across (x).
    pub nx: usize,
    /// Particles along (y).
    pub ny: usize,
    /// Cell size `[dx, dy]`, mm.
    pub cell: Vec2,
}

impl Body {
    /// The rectangle `width x height` at `origin`, spacing about `dx` (all mm).
    pub fn rectangle(origin: Vec2, width: f64, height: f64, dx: f64) -> Body {
        let nx = ((width / dx).round() as usize).max(1);
        let ny = ((height / dx).round() as usize).max(1);
        Body { origin, nx, ny, cell: [width / nx as f64, height / ny as f64] }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the body has no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Particle area (volume per unit thickness), mm².
    pub fn cell_area(&self) -> f64 {
        self.cell[0] * self.cell[1]
    }

    /// Index of the particle in column `i`, row `j`.
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// Reference positions (cell centres), row by row.
    pub fn positions(&self) -> Vec<Vec2> {
        let mut x = Vec::with_capacity(self.len());
        for j in 0..self.ny {
            for i in 0..self.nx {
                x.push([
                    self.origin[0] + (i as f64 + 0.5) * self.cell[0],
                    self.origin[1] + (j as f64 + 0.5) * self.cell[1],
                ]);
            }
        }
        x
    }

    /// The particles the simulation starts from.
    pub fn particles(&self) -> Particles {
        Particles {
            positions: self.positions(),
            area: self.cell_area(),
            cell: self.cell[0].min(self.cell[1]),
        }
    }

    /// The first row (lower face), from `x = origin.x` to the right.
    pub fn lower_face(&self) -> Vec<u32> {
        (0..self.nx).map(|i| self.index(i, 0) as u32).collect()
    }

    /// The perimeter particles as a closed counter-clockwise loop, starting at the
    /// lower-left corner (no particle repeated).
    pub fn perimeter(&self) -> Vec<u32> {
        let (nx, ny) = (self.nx, self.ny);
        if nx == 1 || ny == 1 {
            return (0..self.len() as u32).collect();
        }
        let mut loop_ = Vec::with_capacity(2 * (nx + ny));
        loop_.extend((0..nx).map(|i| self.index(i, 0)));
        loop_.extend((1..ny).map(|j| self.index(nx - 1, j)));
        loop_.extend((0..nx - 1).rev().map(|i| self.index(i, ny - 1)));
        loop_.extend((1..ny - 1).rev().map(|j| self.index(0, j)));
        loop_.into_iter().map(|a| a as u32).collect()
    }
}

/// Particles of equal area at arbitrary positions: what a [`crate::Setup`] starts from.
#[derive(Clone, Debug)]
pub struct Particles {
    /// Reference positions, mm.
    pub positions: Vec<Vec2>,
    /// Area (volume per unit thickness) of each particle, mm².
    pub area: f64,
    /// Smallest side of a particle's cell, mm (the contact offset is half of it).
    pub cell: f64,
}

impl Particles {
    /// The points of the square grid of spacing `dx` (cell centres, aligned with `centre`
    /// offset by half a cell) with `r_inner <= |x - centre| < r_outer`.
    pub fn annulus(centre: Vec2, r_inner: f64, r_outer: f64, dx: f64) -> Particles {
        let n = (r_outer / dx).ceil() as i64;
        let mut positions = Vec::new();
        for j in -n..n {
            for i in -n..n {
                let p = [(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx];
                let r2 = p[0] * p[0] + p[1] * p[1];
                if r2 >= r_inner * r_inner && r2 < r_outer * r_outer {
                    positions.push([centre[0] + p[0], centre[1] + p[1]]);
                }
            }
        }
        Particles { positions, area: dx * dx, cell: dx }
    }

    /// The particles of `self` followed by those of `other` (same area and cell).
    pub fn join(mut self, other: Particles) -> Particles {
        self.positions.extend(other.positions);
        self
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perimeter_is_a_ccw_loop() {
        let b = Body::rectangle([-12.5, -5.0], 12.5, 59.75, 0.625);
        assert_eq!((b.nx, b.ny), (20, 96));
        let x = b.positions();
        let p = b.perimeter();
        assert_eq!(p.len(), 2 * (b.nx + b.ny) - 4);
        let mut sorted = p.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), p.len());
        // Shoelace area positive: counter-clockwise.
        let area: f64 = (0..p.len())
            .map(|k| {
                let (a, c) = (x[p[k] as usize], x[p[(k + 1) % p.len()] as usize]);
                a[0] * c[1] - c[0] * a[1]
            })
            .sum();
        assert!(area > 0.0);
        assert_eq!(b.lower_face()[0], 0);
        assert!(x[b.lower_face()[19] as usize][0] > x[0][0]);
    }

    #[test]
    fn annulus_area_matches_the_ring() {
        let (ri, ro, dx) = (30.0, 40.0, 0.5);
        let p = Particles::annulus([41.0, 0.0], ri, ro, dx);
        let exact = std::f64::consts::PI * (ro * ro - ri * ri);
        // Grid sampling of a smooth region: the area error is of the order of the perimeter times dx/10.
        assert!(
            (p.len() as f64 * p.area - exact).abs() < 0.01 * exact,
            "{} vs {exact}",
            p.len() as f64 * p.area
        );
        assert!(p.positions.iter().all(|x| {
            let r = ((x[0] - 41.0).powi(2) + x[1] * x[1]).sqrt();
            (ri..ro).contains(&r)
        }));
    }
}
