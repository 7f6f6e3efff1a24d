//! Orchestration behind the `ecap-bench` binary: running methods with a cache, the
//! comparison command, and the resolution and stability studies.

pub mod convergence;
pub mod reproduce;
pub mod reproduce_figures;
pub mod runner;
pub mod studies;
pub mod study_figures;
pub mod study_report;
