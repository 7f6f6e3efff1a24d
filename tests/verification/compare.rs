//! Verification of the comparison on real runs of both solvers (SPEC §5): the coarse
//! psi = 45° benchmark, its gate, and its metrics against the analytical values.

use ecap_scene::{Quiet, ResolutionName, Status};

#[test]
fn coarse_psi45_benchmark_gate_and_metrics() {
    let case = ecap_scene::resolve_case("fagan2012-psi45").expect("bundled case");
    let name = case.file.name.clone();
    let sph =
        ecap_sph::run(&case.scene, &case.sph_settings(ResolutionName::Coarse), &name, &Quiet).expect("sph");
    let fem =
        ecap_fem::run(&case.scene, &case.fem_settings(ResolutionName::Coarse), &name, &Quiet).expect("fem");
    assert_eq!(sph.status, Status::Completed, "{}", sph.reason);
    assert_eq!(fem.status, Status::Completed, "{}", fem.reason);
    let dir = std::env::temp_dir().join(format!("ecap-verify-compare-{}", std::process::id()));
    let t0 = std::time::Instant::now();
    let s = ecap_compare::write_report(&case, &sph, &fem, &dir, None).expect("report");
    assert!(t0.elapsed().as_secs_f64() < 120.0, "report took {:?}", t0.elapsed());
    // The gate passes at the case's tolerance and fails at 1e-4.
    let tol = case.file.gate.tip_height_rel_tolerance;
    assert!(
        ecap_compare::gate(&s, tol, case.file.gate.front_distance_w).is_ok(),
        "{:?}",
        ecap_compare::gate(&s, tol, case.file.gate.front_distance_w)
    );
    assert!(ecap_compare::gate(&s, 1e-4, None).is_err());
    let m = |k: &str| &s.metrics[k];
    // Issue 12: the front profile grows with depth for both methods, and the two fronts
    // (within 2 W of each foremost point) lie within 5 % W of each other on average
    // (measured 2.1 % W at the coarse resolution).
    for method in ["sph", "fem"] {
        let prof: Vec<f64> = m("tip_height_mm").extra[&format!("profile_{method}_mm")]
            .as_array()
            .expect("profile")
            .iter()
            .map(|v| v.as_f64().expect("profile value"))
            .collect();
        assert!(prof.windows(2).all(|w| w[1] > w[0]), "{method} profile {prof:?}");
    }
    let (mean, mean_w, _) = ecap_compare::gate::front_distance(&s).expect("front distance");
    assert!(mean > 0.0 && mean_w < 0.05, "front distance {mean} mm");
    for method in ["sph", "fem"] {
        let v = |k: &str| if method == "sph" { m(k).sph } else { m(k).fem }.expect(k);
        // Shear angle within 10 % of atan(1/gamma) with Iwahashi's gamma (30.8° at psi = 45°).
        let a = m("shear_angle_deg").analytic.unwrap();
        assert!((v("shear_angle_deg") - a).abs() < 0.1 * a, "{method} shear {}", v("shear_angle_deg"));
        // ABCD strain within 25 % of Iwahashi (the paper's SPH is 20 % below it at psi = 0).
        let e = m("abcd_strain").analytic.unwrap();
        assert!((v("abcd_strain") - e).abs() < 0.25 * e, "{method} abcd {}", v("abcd_strain"));
        // The billet cannot fill more than the die: psi_eff at least psi, and a small gap.
        assert!(v("psi_eff_deg") > 44.0 && v("psi_eff_deg") < 60.0, "{method} psi_eff {}", v("psi_eff_deg"));
        // Mean force within 25 % of the energy balance W sigma_y0 eps.
        let f = m("mean_force_n_per_mm").analytic.unwrap();
        assert!(
            (v("mean_force_n_per_mm") - f).abs() < 0.25 * f,
            "{method} force {}",
            v("mean_force_n_per_mm")
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
