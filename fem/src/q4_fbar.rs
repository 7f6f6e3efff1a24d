//! 4-node plane-strain quadrilateral, 2x2 Gauss, with the F-bar modification (de Souza Neto,
//! Perić, Dutko & Owen 1996; de Souza Neto et al. book §15.2), or plain (full integration).
//!
//! F-bar, plane strain: `F_bar = (J0 / J)^(1/2) F`, `J0 = det F` at the element centre.
//! Internal force `f_a = sum_gp sigma(F_bar) grad_x N_a dv`. Tangent
//! `K_ab = sum_gp [ grad N_a . a . grad N_b + grad N_a . q (grad0 N_b - grad N_b) ] dv`,
//! `a_ijkl = (1/J0) d tau_ij / d g_kl - sigma_il delta_jk`,
//! `q_ij = (1/2J0) d tau_ij / d g_mm - sigma_ij` (the 2D form of de Souza's q; derived from
//! `delta F_bar F_bar^-1 = g + (1/2)(tr g0 - tr g) I` and `dv = (J / J0) dV_bar`).

use crate::exponential_map::{Constants, M2, PointState, det, inv, update};
use ecap_scene::Element;

/// Gauss abscissa 1/sqrt(3).
const GP: f64 = 0.577_350_269_189_625_8;
/// Natural coordinates of the 4 Gauss points (counter-clockwise like the nodes).
pub const GAUSS: [[f64; 2]; 4] = [[-GP, -GP], [GP, -GP], [GP, GP], [-GP, GP]];
const NODE_XI: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

/// Shape-function derivatives dN_a/dxi at `xi`.
fn dshape(xi: [f64; 2]) -> [[f64; 2]; 4] {
    let mut d = [[0.0; 2]; 4];
    for a in 0..4 {
        let [xa, ya] = NODE_XI[a];
        d[a] = [0.25 * xa * (1.0 + ya * xi[1]), 0.25 * ya * (1.0 + xa * xi[0])];
    }
    d
}

/// Shape functions at `xi`.
pub fn shape(xi: [f64; 2]) -> [f64; 4] {
    let mut n = [0.0; 4];
    for a in 0..4 {
        let [xa, ya] = NODE_XI[a];
        n[a] = 0.25 * (1.0 + xa * xi[0]) * (1.0 + ya * xi[1]);
    }
    n
}

/// Gradients dN_a/dX in the configuration `x` at `xi`, with the Jacobian determinant.
fn gradients(x: &[[f64; 2]; 4], xi: [f64; 2]) -> ([[f64; 2]; 4], f64) {
    let d = dshape(xi);
    let mut j = [[0.0; 2]; 2];
    for a in 0..4 {
        for r in 0..2 {
            for c in 0..2 {
                j[r][c] += x[a][r] * d[a][c];
            }
        }
    }
    let dj = det(&j);
    let ji = inv(&j);
    let mut g = [[0.0; 2]; 4];
    for a in 0..4 {
        for c in 0..2 {
            g[a][c] = d[a][0] * ji[0][c] + d[a][1] * ji[1][c];
        }
    }
    (g, dj)
}

/// Deformation gradient `F = I + sum_a u_a (x) dN_a/dX` (from displacements: no
/// cancellation of the reference coordinates, which matters for nearly incompressible
/// materials where the pressure amplifies round-off in det F).
fn deformation_gradient(x: &[[f64; 2]; 4], grad_ref: &[[f64; 2]; 4]) -> M2 {
    let mut f = [[1.0, 0.0], [0.0, 1.0]];
    for a in 0..4 {
        for i in 0..2 {
            for j in 0..2 {
                f[i][j] += x[a][i] * grad_ref[a][j];
            }
        }
    }
    f
}

/// What one element contributes at the current iterate.
#[derive(Clone, Debug)]
pub struct ElementOut {
    /// Internal force, `[node][dir]` flattened `2a + i`.
    pub force: [f64; 8],
    /// Tangent `K[2a+i][2b+k]` (row-major), only when requested.
    pub stiffness: [[f64; 8]; 8],
    /// Updated quadrature-point states.
    pub states: [PointState; 4],
    /// Cauchy stress `[xx, yy, zz, xy]` at the quadrature points.
    pub stress: [[f64; 4]; 4],
    /// Plastic dissipation of this increment (trapezoidal in the yield stress), N mm / mm.
    pub plastic_work: f64,
    /// Smallest det F (and centre det F for F-bar) over the quadrature points.
    pub min_det: f64,
    /// Current nodal area shares `int N_a dv`.
    pub nodal_area: [f64; 4],
}

impl ElementOut {
    /// Sets `self` to [`ElementOut::undefined`] in place.
    pub fn reset(&mut self, states: &[PointState; 4]) {
        *self = ElementOut::undefined(states);
    }

    /// Zero force and tangent, the states unchanged and `min_det` NaN: an element without a
    /// valid reference Jacobian, which the assembly reports as inverted.
    pub fn undefined(states: &[PointState; 4]) -> ElementOut {
        ElementOut {
            force: [0.0; 8],
            stiffness: [[0.0; 8]; 8],
            states: *states,
            stress: [[0.0; 4]; 4],
            plastic_work: 0.0,
            min_det: f64::NAN,
            nodal_area: [0.0; 4],
        }
    }
}

/// Residual and tangent of one element at nodal displacements `disp`, written into `out`
/// (in place: an output is 1 kB, and the assembly keeps one buffer of them);
/// [`ElementOut::undefined`] when the reference Jacobian is not positive.
pub fn element(
    kind: Element,
    m: &Constants,
    xref: &[[f64; 2]; 4],
    disp: &[[f64; 2]; 4],
    states: &[PointState; 4],
    with_tangent: bool,
    out: &mut ElementOut,
) {
    let mut xcur = *xref;
    for a in 0..4 {
        xcur[a][0] += disp[a][0];
        xcur[a][1] += disp[a][1];
    }
    let xcur = &xcur;
    out.reset(states);
    // Centre quantities for F-bar.
    let (g0_ref, dj0_ref) = gradients(xref, [0.0, 0.0]);
    if dj0_ref <= 0.0 {
        return;
    }
    out.min_det = f64::INFINITY;
    let f0 = deformation_gradient(disp, &g0_ref);
    let j0 = det(&f0);
    let (g0_cur, dj0_cur) = gradients(xcur, [0.0, 0.0]);
    if kind == Element::Q4Fbar {
        out.min_det = j0;
        if j0.is_nan() || j0 <= 0.0 || dj0_cur.is_nan() || dj0_cur <= 0.0 {
            out.min_det = j0.min(dj0_cur);
            return;
        }
    }
    for (gp, &xi) in GAUSS.iter().enumerate() {
        let (g_ref, dj_ref) = gradients(xref, xi);
        if dj_ref <= 0.0 {
            out.reset(states);
            return;
        }
        let f = deformation_gradient(disp, &g_ref);
        let j = det(&f);
        out.min_det = out.min_det.min(j);
        if j.is_nan() || j <= 0.0 {
            return;
        }
        let (g, dj_cur) = gradients(xcur, xi);
        // Current volume element dv = det(dx/dxi) w (w = 1).
        let dv = dj_cur;
        let (fbar, jbar) = if kind == Element::Q4Fbar {
            let r = (j0 / j).sqrt();
            ([[r * f[0][0], r * f[0][1]], [r * f[1][0], r * f[1][1]]], j0)
        } else {
            (f, j)
        };
        let up = update(m, &states[gp], &fbar);
        let sig = [up.tau[0] / jbar, up.tau[1] / jbar, up.tau[2] / jbar, up.tau[3] / jbar];
        let s2 = [[sig[0], sig[3]], [sig[3], sig[1]]];
        let sy_n = m.sigma_y0 + m.h * states[gp].eps_p;
        out.plastic_work += (sy_n + 0.5 * m.h * up.d_eps_p) * up.d_eps_p * dj_ref;
        out.states[gp] = up.state;
        out.stress[gp] = sig;
        let n = shape(xi);
        for a in 0..4 {
            out.nodal_area[a] += n[a] * dv;
            for i in 0..2 {
                // f_ai = sigma_ij N_a,j dv
                out.force[2 * a + i] += (s2[i][0] * g[a][0] + s2[i][1] * g[a][1]) * dv;
            }
        }
        if !with_tangent {
            continue;
        }
        // a_ijkl = (1/J0) dtau_ij/dg_kl - sigma_il delta_jk.
        let mut aa = up.dtau_dg;
        for (i, ai) in aa.iter_mut().enumerate() {
            for (jj, aij) in ai.iter_mut().enumerate() {
                for (k, aijk) in aij.iter_mut().enumerate() {
                    for (l, v) in aijk.iter_mut().enumerate() {
                        *v /= jbar;
                        if jj == k {
                            *v -= s2[i][l];
                        }
                    }
                }
            }
        }
        // q_ij = (1/2J0) dtau_ij/dg_mm - sigma_ij (F-bar only).
        let mut q = [[0.0; 2]; 2];
        if kind == Element::Q4Fbar {
            for i in 0..2 {
                for jj in 0..2 {
                    q[i][jj] = 0.5 * (up.dtau_dg[i][jj][0][0] + up.dtau_dg[i][jj][1][1]) / jbar - s2[i][jj];
                }
            }
        }
        for a in 0..4 {
            for i in 0..2 {
                // c_kl = N_a,j a_ijkl
                let mut c = [[0.0; 2]; 2];
                for k in 0..2 {
                    for l in 0..2 {
                        c[k][l] = g[a][0] * aa[i][0][k][l] + g[a][1] * aa[i][1][k][l];
                    }
                }
                let qa = g[a][0] * q[i][0] + g[a][1] * q[i][1];
                for b in 0..4 {
                    for k in 0..2 {
                        let mut v = c[k][0] * g[b][0] + c[k][1] * g[b][1];
                        if kind == Element::Q4Fbar {
                            v += qa * (g0_cur[b][k] - g[b][k]);
                        }
                        out.stiffness[2 * a + i][2 * b + k] += v * dv;
                    }
                }
            }
        }
    }
}

/// Extrapolates quadrature-point values to the element's nodes (bilinear through the
/// 2x2 Gauss points, evaluated at the nodes' natural coordinates scaled by sqrt(3)).
pub fn extrapolate(values: &[f64; 4]) -> [f64; 4] {
    let s3 = 3f64.sqrt();
    let mut out = [0.0; 4];
    for (a, o) in out.iter_mut().enumerate() {
        let xi = [NODE_XI[a][0] * s3, NODE_XI[a][1] * s3];
        let n = shape(xi);
        *o = (0..4).map(|g| n[g] * values[g]).sum();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(
        kind: Element,
        m: &Constants,
        xref: &[[f64; 2]; 4],
        disp: &[[f64; 2]; 4],
        tangent: bool,
    ) -> ElementOut {
        let states = [PointState::default(); 4];
        let mut out = ElementOut::undefined(&states);
        element(kind, m, xref, disp, &states, tangent, &mut out);
        out
    }

    /// Element tangent against central differences of the element residual, plastic state.
    #[test]
    fn element_tangent_matches_finite_differences() {
        let m = Constants { g: 46616.5, k: 121568.6, sigma_y0: 400.0, h: 1860.0 };
        let xref = [[0.0, 0.0], [1.0, 0.1], [1.2, 1.1], [-0.1, 0.9]];
        let xcur = [[0.01, -0.02], [0.03, -0.02], [-0.05, -0.05], [0.02, 0.05]];
        for kind in [Element::Q4Fbar, Element::Q4] {
            let e = eval(kind, &m, &xref, &xcur, true);
            assert!(e.states.iter().all(|s| s.eps_p > 0.0), "expected plastic flow");
            let h = 1e-7;
            let mut worst: f64 = 0.0;
            let scale = e.stiffness.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
            for col in 0..8 {
                let mut xp = xcur;
                let mut xm = xcur;
                xp[col / 2][col % 2] += h;
                xm[col / 2][col % 2] -= h;
                let fp = eval(kind, &m, &xref, &xp, false).force;
                let fm = eval(kind, &m, &xref, &xm, false).force;
                for row in 0..8 {
                    let fd = (fp[row] - fm[row]) / (2.0 * h);
                    worst = worst.max((fd - e.stiffness[row][col]).abs());
                }
            }
            assert!(worst < 1e-6 * scale, "{kind:?}: tangent error {worst} of {scale}");
        }
    }
}
