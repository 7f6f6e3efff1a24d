//! Observed order and Richardson extrapolation of the sweep.

use ecap_compare::convergence::{grid_convergence, richardson};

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

/// GCI on an exact power law: the extrapolated value is the limit and lies in the band.
#[test]
fn gci_band_holds_the_limit_of_a_power_law() {
    let f = |h: f64| 4000.0 - 300.0 * h.powf(1.2);
    let pts: Vec<_> = [2.0, 1.0, 0.5, 0.25].iter().map(|&h| (h, f(h))).collect();
    let e = grid_convergence(&pts).unwrap();
    assert_eq!(e.finest_h_mm, 0.25);
    assert!((e.order.unwrap() - 1.2).abs() < 1e-9);
    assert!(e.asymptotic);
    assert!((e.value - 4000.0).abs() < 1e-6, "{e:?}");
    assert!(e.band[0] <= 4000.0 && 4000.0 <= e.band[1], "{e:?}");
    // GCI_fine = 1.25 |f2 - f1| / |f1| / (2^p - 1).
    let gci = 1.25 * (f(0.5) - f(0.25)).abs() / f(0.25) / (2f64.powf(1.2) - 1.0);
    assert!((e.gci_fine - gci).abs() < 1e-12);
    assert!((e.asymptotic_ratio.unwrap() - f(0.25) / f(0.5)).abs() < 1e-9);
}

/// Oscillating rungs have no order: the band is three times their spread, not asymptotic.
#[test]
fn gci_of_oscillating_rungs_is_three_times_the_spread() {
    let e = grid_convergence(&[(1.0, 1.0), (0.5, 1.2), (0.25, 1.1)]).unwrap();
    assert!(e.order.is_none() && !e.asymptotic);
    assert!((e.gci_fine - 3.0 * 0.1 / 1.1).abs() < 1e-12, "{e:?}");
    assert_eq!(e.value, 1.1);
    let fast = grid_convergence(&[(1.0, 1.0), (0.5, 1.9), (0.25, 1.99)]).unwrap();
    assert!(fast.order.unwrap() > 3.0 && !fast.asymptotic, "an order above 3 is not trusted: {fast:?}");
}
