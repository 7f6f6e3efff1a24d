//! The SPH ECAP run as plain data: the simulation's state and the run's own bookkeeping
//! (frames and history so far, the next frame, the force-averaging interval, wall time),
//! what a checkpoint stores and [`crate::run_controlled`] resumes from, bitwise.

use crate::simulation::SimulationState;
use ecap_scene::{Frame, HistorySample};
use serde::{Deserialize, Serialize};

/// A pressing run part way through.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SphState {
    pub(crate) sim: SimulationState,
    pub(crate) pressing: Pressing,
    /// Piston travel reached, mm.
    pub(crate) stroke_mm: f64,
}

/// The run loop's bookkeeping beside the simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Pressing {
    pub frames: Vec<Frame>,
    pub history: Vec<HistorySample>,
    pub next_frame: usize,
    pub last_travel: f64,
    pub last_work: f64,
    pub output_s: f64,
    /// Wall time of the earlier sessions (the state's, when taken), s.
    pub wall_s: f64,
}

impl SphState {
    /// Piston travel reached, mm.
    pub fn stroke_mm(&self) -> f64 {
        self.stroke_mm
    }

    /// Wall time spent so far, s.
    pub fn wall_s(&self) -> f64 {
        self.pressing.wall_s
    }
}
