//! What a [`Simulation`] is as plain data: the state that [`Simulation::snapshot`] takes and
//! [`Simulation::restore`] continues from, bitwise (a checkpoint's simulation part).

use super::Simulation;
use crate::SphError;
use crate::contact::Clearance;
use crate::energy::{Account, Powers};
use crate::rates::Rate;
use crate::state::State;
use ecap_scene::Vec2;

/// Everything of a [`Simulation`] that changes as it steps: with the same [`super::Setup`],
/// what [`Simulation::restore`] needs to go on exactly (bitwise) as the original would have.
/// The neighbour list is not stored: it is rebuilt from the positions it was built at.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationState {
    now: State,
    eps_p: Vec<f64>,
    k1: Vec<Rate>,
    k2: Vec<Rate>,
    k1_current: bool,
    wall_force1: Vec<f64>,
    wall_force2: Vec<f64>,
    power1: Powers,
    power2: Powers,
    clearance: Vec<Clearance>,
    plastic_increment: Vec<f64>,
    built_at: Vec<Vec2>,
    displacement: f64,
    t: f64,
    steps: u64,
    rebuilds: u64,
    v_max: f64,
    kinetic: f64,
    kinetic0: f64,
    plastic_work: f64,
    external_work: f64,
    wall_forces: Vec<f64>,
    wall_work: Vec<f64>,
    account: Account,
    timers: [f64; 5],
}

impl Simulation {
    /// The state that [`Simulation::restore`] continues from.
    pub fn snapshot(&self) -> SimulationState {
        SimulationState {
            now: self.now.clone(),
            eps_p: self.eps_p.clone(),
            k1: self.k1.clone(),
            k2: self.k2.clone(),
            k1_current: self.k1_current,
            wall_force1: self.wall_force1.clone(),
            wall_force2: self.wall_force2.clone(),
            power1: self.power1,
            power2: self.power2,
            clearance: self.clearance.clone(),
            plastic_increment: self.plastic_increment.clone(),
            built_at: self.neighbours.built_at().to_vec(),
            displacement: self.displacement,
            t: self.t,
            steps: self.steps,
            rebuilds: self.rebuilds,
            v_max: self.v_max,
            kinetic: self.kinetic,
            kinetic0: self.kinetic0,
            plastic_work: self.plastic_work,
            external_work: self.external_work,
            wall_forces: self.wall_forces.clone(),
            wall_work: self.wall_work.clone(),
            account: self.account,
            timers: self.timers,
        }
    }

    /// Continues from `state`, a [`Simulation::snapshot`] of a simulation of the same setup;
    /// a state of another size (particles or walls) is refused and `self` left as it was.
    pub fn restore(&mut self, state: SimulationState) -> Result<(), SphError> {
        let (n, nw) = (self.len(), self.walls.len());
        let fits = [
            state.now.x.len(),
            state.now.v.len(),
            state.now.rho.len(),
            state.now.s.len(),
            state.eps_p.len(),
            state.k1.len(),
            state.k2.len(),
            state.plastic_increment.len(),
            state.built_at.len(),
        ]
        .iter()
        .all(|&l| l == n)
            && [state.wall_force1.len(), state.wall_force2.len(), state.clearance.len()]
                .iter()
                .all(|&l| l == n * nw)
            && state.wall_forces.len() == nw
            && state.wall_work.len() == nw;
        if !fits {
            return Err(SphError::Resume(format!(
                "the state does not fit this setup of {n} particles and {nw} walls"
            )));
        }
        self.neighbours.rebuild(&state.built_at).map_err(|o| {
            SphError::Resume(format!("rebuilding the neighbour list: particle {} overflows", o.particle))
        })?;
        self.pred = state.now.clone();
        self.now = state.now;
        self.eps_p = state.eps_p;
        self.k1 = state.k1;
        self.k2 = state.k2;
        self.k1_current = state.k1_current;
        self.wall_force1 = state.wall_force1;
        self.wall_force2 = state.wall_force2;
        self.power1 = state.power1;
        self.power2 = state.power2;
        self.clearance = state.clearance;
        self.plastic_increment = state.plastic_increment;
        self.displacement = state.displacement;
        self.t = state.t;
        self.steps = state.steps;
        self.rebuilds = state.rebuilds;
        self.v_max = state.v_max;
        self.kinetic = state.kinetic;
        self.kinetic0 = state.kinetic0;
        self.plastic_work = state.plastic_work;
        self.external_work = state.external_work;
        self.wall_forces = state.wall_forces;
        self.wall_work = state.wall_work;
        self.account = state.account;
        self.timers = state.timers;
        Ok(())
    }
}
