//! Observed order and Richardson extrapolation of the sweep.

use ecap_bench::convergence::richardson;

#[test]
fn recovers_a_known_power_law() {
    let f = |h: f64| 2.0 + 3.0 * h.powf(1.5);
    let pts: Vec<_> = [1.0, 0.7, 0.5, 0.35].iter().map(|&h| (h, f(h))).collect();
    let r = richardson(&pts).unwrap();
    // Uses the three finest rungs (0.35, 0.5, 0.7).
    assert!((r.order - 1.5).abs() < 1e-9, "{r:?}");
    assert!((r.extrapolated - 2.0).abs() < 1e-9, "{r:?}");
}

#[test]
fn oscillating_ladders_have_no_order() {
    assert!(richardson(&[(1.0, 1.0), (0.5, 2.0), (0.25, 1.5)]).is_none());
    assert!(richardson(&[(1.0, 1.0), (0.5, 2.0)]).is_none());
}
