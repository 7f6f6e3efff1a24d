//! Unit tests: one module per crate (scene, compare) and the run cache, fast.
mod unit {
    mod cache;
    mod compare;
    mod convergence;
    mod scene;
}
