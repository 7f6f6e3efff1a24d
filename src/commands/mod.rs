//! The bodies of the `ecap-bench` commands, one module each; `main.rs` parses and dispatches.

pub mod cache;
pub mod cases;
pub mod check;
pub mod compare;
pub mod planning;
pub mod run;
pub mod study;

use anyhow::{Context, Result};
use ecap_scene::ResolutionName;
use std::path::PathBuf;

/// Options shared by every command that runs a solver.
#[derive(Clone, Debug)]
pub struct RunFlags {
    /// Named resolution from the case file.
    pub resolution: ResolutionName,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// No progress bars.
    pub quiet: bool,
}

/// Sets the global thread pool to `n` threads (none given: rayon's default, all cores).
pub fn set_threads(n: Option<usize>) -> Result<()> {
    if let Some(n) = n {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("setting up the thread pool")?;
    }
    Ok(())
}

/// Where user runs go by default: `out/`, outside the committed `reports/` references.
pub fn out_root() -> PathBuf {
    PathBuf::from("out")
}
