//! The FEM ECAP run at a converged increment as plain data: the solver's converged state and
//! the run loop's bookkeeping (frames and history so far, stroke, increment size, stall
//! guard), what a checkpoint stores and [`crate::run_controlled`] resumes from.
//!
//! A restored solver has no stored factorisation; every increment builds its own (the LU
//! each iteration, or the Krylov preconditioner at its first solve), so a resumed run
//! repeats the uninterrupted one bitwise.

use crate::FemError;
use crate::exponential_map::{M2, PointState};
use crate::model::Solver;
use ecap_scene::{Frame, HistorySample, StageTimers};
use serde::{Deserialize, Serialize};

/// A pressing run at its last converged increment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FemState {
    pub(crate) solver: SolverState,
    pub(crate) pressing: Pressing,
}

impl FemState {
    /// Piston travel reached, mm.
    pub fn stroke_mm(&self) -> f64 {
        self.pressing.s
    }

    /// Wall time spent so far, s.
    pub fn wall_s(&self) -> f64 {
        self.pressing.wall_s
    }
}

/// One quadrature point's converged state ([`PointState`] as data).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct PointData {
    be: [f64; 4],
    eps_p: f64,
    f: M2,
}

impl From<&PointState> for PointData {
    fn from(p: &PointState) -> Self {
        PointData { be: p.be, eps_p: p.eps_p, f: p.f }
    }
}

impl From<PointData> for PointState {
    fn from(p: PointData) -> Self {
        PointState { be: p.be, eps_p: p.eps_p, f: p.f }
    }
}

/// Everything of a [`Solver`] that an accepted increment changes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct SolverState {
    u: Vec<f64>,
    last_increment: Vec<f64>,
    states: Vec<[PointData; 4]>,
    stress: Vec<[[f64; 4]; 4]>,
    force: Vec<f64>,
    nodal_area: Vec<f64>,
    plastic_work: f64,
    timers: StageTimers,
    iterations: u64,
    load_factor: f64,
    contact_force: Vec<[f64; 2]>,
    factorisations: u64,
    krylov_iterations: u64,
    /// The friction's slip history (empty for a frictionless run; absent in older states).
    #[serde(default)]
    slip: Vec<f64>,
    /// Accumulated frictional dissipation, N mm / mm.
    #[serde(default)]
    friction_work: f64,
    /// The piston face's slip history (empty while the piston is frictionless).
    #[serde(default)]
    piston_slip: Vec<f64>,
}

impl SolverState {
    /// The converged state of `solver`.
    pub(crate) fn of(solver: &Solver) -> Self {
        SolverState {
            u: solver.u.clone(),
            last_increment: solver.last_increment.clone(),
            states: solver.point_states().iter().map(|q| q.each_ref().map(PointData::from)).collect(),
            stress: solver.stress.clone(),
            force: solver.force.clone(),
            nodal_area: solver.nodal_area.clone(),
            plastic_work: solver.plastic_work,
            timers: solver.timers.clone(),
            iterations: solver.iterations,
            load_factor: solver.load_factor,
            contact_force: solver.contact_force.clone(),
            factorisations: solver.factorisations,
            krylov_iterations: solver.krylov_iterations,
            slip: solver.slip.clone(),
            friction_work: solver.friction_work,
            piston_slip: solver.piston_slip.clone(),
        }
    }

    /// Puts the state into `solver`, a fresh solver of the same model; a state of another
    /// size is refused and `solver` left as it was.
    pub(crate) fn restore(self, solver: &mut Solver) -> Result<(), FemError> {
        let fits = self.u.len() == solver.u.len()
            && self.last_increment.len() == solver.u.len()
            && self.force.len() == solver.force.len()
            && self.states.len() == solver.point_states().len()
            && self.stress.len() == solver.stress.len()
            && self.nodal_area.len() == solver.nodal_area.len()
            && self.contact_force.len() == solver.contact_force.len()
            && self.slip.len() == solver.slip.len()
            && self.piston_slip.len() == solver.piston_slip.len();
        if !fits {
            return Err(FemError::Resume(format!(
                "the state does not fit this mesh of {} dofs and {} elements ({} slip values)",
                solver.u.len(),
                solver.stress.len(),
                solver.slip.len()
            )));
        }
        solver.u = self.u;
        solver.last_increment = self.last_increment;
        solver.restore_point_states(self.states.into_iter().map(|q| q.map(PointState::from)).collect());
        solver.stress = self.stress;
        solver.force = self.force;
        solver.nodal_area = self.nodal_area;
        solver.plastic_work = self.plastic_work;
        solver.timers = self.timers;
        solver.iterations = self.iterations;
        solver.load_factor = self.load_factor;
        solver.contact_force = self.contact_force;
        solver.factorisations = self.factorisations;
        solver.krylov_iterations = self.krylov_iterations;
        solver.slip = self.slip;
        solver.friction_work = self.friction_work;
        solver.piston_slip = self.piston_slip;
        Ok(())
    }
}

/// The ECAP run loop's state after an accepted increment (the start of the next attempt).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Pressing {
    pub frames: Vec<Frame>,
    pub history: Vec<HistorySample>,
    pub next_frame: usize,
    /// Stroke reached, mm.
    pub s: f64,
    /// Next increment, mm.
    pub step: f64,
    pub last_step: f64,
    pub last_dt: f64,
    pub cutbacks: usize,
    pub increments: u64,
    /// Stall guard: stroke and attempts since it last advanced a whole largest increment.
    pub anchor: f64,
    pub attempts: usize,
    /// Wall time of the earlier sessions (the state's, when taken), s.
    pub wall_s: f64,
}
