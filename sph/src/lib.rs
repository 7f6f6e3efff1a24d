//! Updated-Lagrangian elastoplastic SPH for the ECAP billet in plane strain (SPEC §2).

use ecap_scene::{Method, Progress, RunResult, Scene, SphSettings};
use thiserror::Error;

/// Errors that prevent an SPH run from starting (a run that goes unstable is a
/// `RunResult` with status `failed`, not an error).
#[derive(Debug, Error)]
pub enum SphError {
    /// Settings that cannot be used.
    #[error("SPH settings: {0}")]
    Settings(String),
}

/// Runs the scene with SPH at `settings.spacing_mm`.
pub fn run(
    scene: &Scene,
    settings: &SphSettings,
    case: &str,
    _progress: &dyn Progress,
) -> Result<RunResult, SphError> {
    Ok(RunResult::not_implemented(Method::Sph, case, settings.spacing_mm, scene.stroke))
}
