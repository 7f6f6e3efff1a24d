//! Unit tests: one module per crate (scene, compare), fast.
mod unit {
    mod compare;
    mod convergence;
    mod scene;
}
