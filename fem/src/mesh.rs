//! Structured quadrilateral mesh of a rectangle, with the billet's node sets.

/// A mesh of 4-node quadrilaterals: reference node positions and counter-clockwise cells.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Reference node positions, mm.
    pub nodes: Vec<[f64; 2]>,
    /// Four node indices per element, counter-clockwise.
    pub cells: Vec<[usize; 4]>,
    /// Named node sets of a structured mesh (empty for a general mesh).
    pub sets: NodeSets,
}

/// Node sets of a structured rectangle.
#[derive(Clone, Debug, Default)]
pub struct NodeSets {
    /// Lower edge, ordered from the left (x = origin) to the right.
    pub bottom: Vec<usize>,
    /// Upper edge, ordered left to right.
    pub top: Vec<usize>,
    /// Left edge, ordered bottom to top.
    pub left: Vec<usize>,
    /// Right edge, ordered bottom to top.
    pub right: Vec<usize>,
    /// The reference perimeter, a closed counter-clockwise loop (no repeated node).
    pub boundary: Vec<usize>,
}

impl Mesh {
    /// `nx x ny` elements over `width x height` with the lower-left corner at `origin`.
    pub fn rectangle(origin: [f64; 2], width: f64, height: f64, nx: usize, ny: usize) -> Mesh {
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1));
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push([
                    origin[0] + width * i as f64 / nx as f64,
                    origin[1] + height * j as f64 / ny as f64,
                ]);
            }
        }
        let mut cells = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                cells.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let bottom: Vec<usize> = (0..=nx).map(|i| id(i, 0)).collect();
        let top: Vec<usize> = (0..=nx).map(|i| id(i, ny)).collect();
        let left: Vec<usize> = (0..=ny).map(|j| id(0, j)).collect();
        let right: Vec<usize> = (0..=ny).map(|j| id(nx, j)).collect();
        let mut boundary = bottom.clone();
        boundary.extend(right.iter().skip(1));
        boundary.extend(top.iter().rev().skip(1));
        boundary.extend(left.iter().rev().skip(1).take(ny.saturating_sub(1)));
        Mesh { nodes, cells, sets: NodeSets { bottom, top, left, right, boundary } }
    }

    /// The billet of `width x length` at `origin` with element size `h`:
    /// `round(W/h)` elements across, `round(L/h)` along.
    pub fn billet(origin: [f64; 2], width: f64, length: f64, h: f64) -> Mesh {
        let nx = ((width / h).round() as usize).max(1);
        let ny = ((length / h).round() as usize).max(1);
        Mesh::rectangle(origin, width, length, nx, ny)
    }

    /// Nodes whose reference height above `y_ref` lies in `[from, to]` (the ABCD band).
    pub fn nodes_in_band(&self, y_ref: f64, from: f64, to: f64) -> Vec<usize> {
        let tol = 1e-9 * (to - from).abs().max(1.0);
        (0..self.nodes.len())
            .filter(|&n| {
                let d = self.nodes[n][1] - y_ref;
                d >= from - tol && d <= to + tol
            })
            .collect()
    }
}
