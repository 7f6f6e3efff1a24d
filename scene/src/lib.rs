//! The ECAP scene shared by the SPH and FEM solvers and the comparison: die geometry,
//! material, case files, the J2 radial return, the analytical formulas and the common
//! run result (SPEC §1, §4, §5).

pub mod bundled;
pub mod case;
pub mod die;
pub mod error;
pub mod io;
pub mod iwahashi1996;
pub mod material;
pub mod motion;
pub mod progress;
pub mod result;
pub mod timers;
pub mod validate;
pub mod vec2;
pub mod wilkins_return;

pub use case::{Case, CaseFile, Element, FemSettings, Kernel, ResolutionName, Scene, SphSettings};
pub use die::{Die, Piston, WallQuery};
pub use error::CaseError;
pub use material::Material;
pub use motion::Motion;
pub use progress::{Progress, Quiet};
pub use result::{
    Cost, Discretisation, Frame, HistorySample, Method, Points, RunResult, RunSummary, Status, Surfaces,
};
pub use timers::StageTimers;
pub use vec2::Vec2;

/// Resolves CASE as given on the command line: a path to a TOML file, else a bundled case
/// name, else `cases/<name>.toml` under the current directory.
pub fn resolve_case(spec: &str) -> Result<Case, CaseError> {
    let path = std::path::Path::new(spec);
    if path.is_file() {
        return Case::load(path);
    }
    if let Some(text) = bundled::find(spec) {
        return Case::parse(text, &format!("bundled:{spec}"));
    }
    let local = std::path::Path::new("cases").join(format!("{spec}.toml"));
    if local.is_file() {
        return Case::load(&local);
    }
    Err(CaseError::NotFound(spec.to_string()))
}
