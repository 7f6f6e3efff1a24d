//! Orchestration behind the `ecap-bench` binary: running methods with a cache, the
//! comparison command, the resolution and stability studies and the colliding rings.

pub mod cache;
pub mod estimate;
pub mod plan;
pub mod reproduce;
pub mod reproduce_figures;
pub mod revision;
pub mod rings_figures;
pub mod rings_study;
pub mod runner;
pub mod studies;
pub mod study_figures;
pub mod study_report;
