//! Cooperative stopping of a long run: the solver asks whoever runs it, once per step (SPH)
//! or accepted increment (FEM), whether to go on, hand over its state for a checkpoint, or
//! hand it over and stop (a scheduler's SIGTERM). The runner owns signals and files.

use crate::RunResult;

/// What the runner wants after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Directive {
    /// Go on.
    Continue,
    /// Hand the state to [`Control::checkpoint`], then go on.
    Checkpoint,
    /// Hand the state to [`Control::checkpoint`], then return [`Outcome::Stopped`].
    Stop,
}

/// The runner's side of a controlled run; `S` is the solver's resumable state.
pub trait Control<S>: Sync {
    /// Called once per step or accepted increment: must be cheap.
    fn poll(&self) -> Directive;
    /// Receives the state after a [`Directive::Checkpoint`] or [`Directive::Stop`].
    fn checkpoint(&self, state: &S);
}

/// Never checkpoints, never stops.
pub struct Uncontrolled;

impl<S> Control<S> for Uncontrolled {
    fn poll(&self) -> Directive {
        Directive::Continue
    }
    fn checkpoint(&self, _: &S) {}
}

/// How a controlled run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Completed or failed: the run's result.
    Finished(Box<RunResult>),
    /// Stopped on request after its state went to [`Control::checkpoint`].
    Stopped,
}
