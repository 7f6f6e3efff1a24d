//! The per-step totals over the particles (kinetic energy, plastic work,
//! largest speed and displacement since the neighbour list was built, finiteness), in fixed
//! chunks added in chunk order: the result does not depend on the thread count.

use crate::state::State;
use ecap_scene::Vec2;
use rayon::prelude::*;

/// Particles per partial sum of the per-step totals.
const TOTALS_CHUNK: usize = 1024;

/// One chunk's share of the per-step totals.
#[derive(Clone, Copy, Debug, Default)]
struct Chunk {
    kinetic: f64,
    v2_max: f64,
    plastic: f64,
    d2_max: f64,
    finite: bool,
}

/// The totals of the state at the end of a step.
#[derive(Clone, Copy, Debug)]
pub(super) struct StepTotals {
    /// Kinetic energy, N mm/mm.
    pub kinetic: f64,
    /// Largest particle speed, mm/s.
    pub v_max: f64,
    /// Largest displacement since the neighbour list was built at `built_at`, mm.
    pub displacement: f64,
    /// Whether every position and density is finite.
    pub finite: bool,
}

/// The totals of the particles of state `st` (the neighbour list built at `built_at`) and
/// mass `m`, with this step's plastic work per particle `dwp` added
/// to `plastic_work` chunk by chunk.
pub(super) fn step_totals(
    st: &State,
    built_at: &[Vec2],
    m: &[f64],
    dwp: &[f64],
    plastic_work: &mut f64,
) -> StepTotals {
    let parts: Vec<Chunk> =
        st.v.par_chunks(TOTALS_CHUNK)
            .zip(st.x.par_chunks(TOTALS_CHUNK))
            .zip(built_at.par_chunks(TOTALS_CHUNK))
            .zip(st.rho.par_chunks(TOTALS_CHUNK))
            .zip(m.par_chunks(TOTALS_CHUNK))
            .zip(dwp.par_chunks(TOTALS_CHUNK))
            .map(|(((((v, x), x0), rho), m), dwp)| {
                let mut t = Chunk { finite: true, ..Chunk::default() };
                for a in 0..v.len() {
                    let v2 = v[a][0] * v[a][0] + v[a][1] * v[a][1];
                    t.kinetic += 0.5 * m[a] * v2;
                    t.v2_max = t.v2_max.max(v2);
                    t.plastic += dwp[a];
                    let d = [x[a][0] - x0[a][0], x[a][1] - x0[a][1]];
                    t.d2_max = t.d2_max.max(d[0] * d[0] + d[1] * d[1]);
                    t.finite &= x[a][0].is_finite() && x[a][1].is_finite() && rho[a].is_finite();
                }
                t
            })
            .collect();
    let (mut kinetic, mut v_max, mut d2_max, mut finite) = (0.0, 0.0f64, 0.0f64, true);
    for t in parts {
        kinetic += t.kinetic;
        v_max = v_max.max(t.v2_max);
        d2_max = d2_max.max(t.d2_max);
        *plastic_work += t.plastic;
        finite &= t.finite;
    }
    StepTotals { kinetic, v_max: v_max.sqrt(), displacement: d2_max.sqrt(), finite }
}

/// Kinetic energy `sum m v²/2` of particles of mass `mass` moving at `v`, N mm/mm.
pub(super) fn kinetic_energy(mass: &[f64], v: &[Vec2]) -> f64 {
    mass.iter().zip(v).map(|(m, u)| 0.5 * m * (u[0] * u[0] + u[1] * u[1])).sum()
}
