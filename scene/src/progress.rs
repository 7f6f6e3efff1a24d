//! Progress reporting from a solver to whoever runs it (the binary draws a bar).

/// Receives the stroke reached; called from the solver's thread, cheaply and often.
pub trait Progress: Sync {
    /// `reached_mm` of `total_mm` piston travel done; `message` a short status.
    fn update(&self, reached_mm: f64, total_mm: f64, message: &str);
}

/// Discards progress.
pub struct Quiet;

impl Progress for Quiet {
    fn update(&self, _: f64, _: f64, _: &str) {}
}
