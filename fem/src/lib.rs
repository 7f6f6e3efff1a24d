//! Implicit updated-Lagrangian plane-strain FEM reference for the ECAP billet (SPEC §3).

use ecap_scene::{FemSettings, Method, Progress, RunResult, Scene};
use thiserror::Error;

/// Errors that prevent an FEM run from starting (a run that fails part way is a
/// `RunResult` with status `failed`, not an error).
#[derive(Debug, Error)]
pub enum FemError {
    /// Settings that cannot be used.
    #[error("FEM settings: {0}")]
    Settings(String),
}

/// Runs the scene with FEM at `settings.element_mm`.
pub fn run(
    scene: &Scene,
    settings: &FemSettings,
    case: &str,
    _progress: &dyn Progress,
) -> Result<RunResult, FemError> {
    Ok(RunResult::not_implemented(Method::Fem, case, settings.element_mm, scene.stroke))
}
