//! The shared scene: die geometry, case validation, analytical formulas.

use ecap_scene::iwahashi1996::{alkorta_strain, effective_outer_angle, iwahashi_strain, shear_angle};
use ecap_scene::{Case, CaseError, Die};
use proptest::prelude::*;

const W: f64 = 12.5;

fn die(psi_deg: f64) -> Die {
    Die::new(W, 90f64.to_radians(), psi_deg.to_radians(), 0.0)
}

#[test]
fn psi45_arc_radius_and_ends_match_the_spec() {
    let g = die(45.0).geometry();
    assert!((g.arc_radius_mm - 13.530).abs() < 5e-4, "R = {}", g.arc_radius_mm);
    assert!((g.arc_end_entry_mm[0] + 12.5).abs() < 1e-12);
    assert!((g.arc_end_entry_mm[1] + 5.178).abs() < 5e-4, "{:?}", g.arc_end_entry_mm);
    assert!((g.arc_end_exit_mm[0] + 5.178).abs() < 5e-4, "{:?}", g.arc_end_exit_mm);
    assert!((g.arc_end_exit_mm[1] + 12.5).abs() < 1e-12);
}

#[test]
fn psi0_is_the_sharp_corner() {
    let d = die(0.0);
    let g = d.geometry();
    for p in [g.arc_end_entry_mm, g.arc_end_exit_mm, g.sharp_outer_corner_mm] {
        assert!((p[0] + W).abs() < 1e-12 && (p[1] + W).abs() < 1e-12, "{p:?}");
    }
    // A point inside near the corner is W/10 from both walls; the corner itself is on the wall.
    assert!((d.distance([-0.9 * W, -0.9 * W]) + 0.1 * W).abs() < 1e-12);
    assert!(d.distance([-W, -W]).abs() < 1e-12);
    // Outside, diagonally beyond the corner: distance to the corner point.
    assert!((d.distance([-W - 1.0, -W - 1.0]) - 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn psi90_is_the_tangent_arc_of_radius_w() {
    let d = die(90.0);
    let g = d.geometry();
    assert!((g.arc_radius_mm - W).abs() < 1e-12);
    assert!((g.arc_end_entry_mm[1]).abs() < 1e-12 && (g.arc_end_exit_mm[0]).abs() < 1e-12);
    // Every point at radius r < W in the lower-left quadrant is W - r from the arc.
    // (Radius 10 between 200° and 250°: farther from the inner walls than from the arc.)
    for k in 0..20 {
        let a = (200.0 + 50.0 * k as f64 / 19.0).to_radians();
        let p = [10.0 * a.cos(), 10.0 * a.sin()];
        assert!((d.distance(p) + (W - 10.0)).abs() < 1e-12, "at {p:?}");
    }
}

#[test]
fn normals_point_into_the_die() {
    let d = die(45.0);
    // Entry outer wall, exit floor, inner walls, arc.
    let cases = [
        ([-12.0, 20.0], [-1.0, 0.0]),
        ([20.0, -12.0], [0.0, -1.0]),
        ([-0.5, 20.0], [1.0, 0.0]),
        ([20.0, -0.5], [0.0, 1.0]),
    ];
    for (p, n) in cases {
        let q = d.query(p);
        assert!((q.normal[0] - n[0]).abs() < 1e-12 && (q.normal[1] - n[1]).abs() < 1e-12, "{p:?}: {q:?}");
        assert!((q.distance + 0.5).abs() < 1e-12);
    }
    let q = d.query([-9.0, -9.0]);
    let r = (2.0f64).sqrt() * 9.0;
    let s = -1.0 / 2f64.sqrt();
    assert!((q.distance - (r - 13.5299)).abs() < 1e-3, "{q:?}");
    assert!((q.normal[0] - s).abs() < 1e-12 && (q.normal[1] - s).abs() < 1e-12);
}

/// The die walls of phi = 90° as a dense closed polygon, closed far away: an independent
/// reference for distance and inside/outside.
fn reference_polygon(psi_deg: f64) -> Vec<[f64; 2]> {
    let psi = psi_deg.to_radians();
    let half = 0.5 * (std::f64::consts::FRAC_PI_2 + psi);
    let r = W / half.sin();
    let a = W / half.tan();
    let far = 80.0;
    let n = 4000;
    let mut poly = Vec::new();
    let seg = |poly: &mut Vec<[f64; 2]>, p: [f64; 2], q: [f64; 2]| {
        for i in 0..n {
            let t = i as f64 / n as f64;
            poly.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    };
    seg(&mut poly, [0.0, far], [0.0, 0.0]);
    seg(&mut poly, [0.0, 0.0], [far, 0.0]);
    seg(&mut poly, [far, 0.0], [far, -W]);
    seg(&mut poly, [far, -W], [-a, -W]);
    let mid = 1.25 * std::f64::consts::PI;
    for i in 0..n {
        let ang = mid + 0.5 * psi - psi * i as f64 / n as f64;
        poly.push([r * ang.cos(), r * ang.sin()]);
    }
    seg(&mut poly, [-W, -a], [-W, far]);
    seg(&mut poly, [-W, far], [0.0, far]);
    poly
}

fn inside_polygon(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn distance_to_polyline(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    // The far closing segments are not die walls: skip them by staying near the corner.
    poly.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let ab = [b[0] - a[0], b[1] - a[1]];
            let t = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1]))
                .clamp(0.0, 1.0);
            let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Sign and magnitude against the independent dense polygon, for psi in {0, 30, 45, 90}.
    #[test]
    fn distance_matches_an_independent_polygon(x in -25.0f64..25.0, y in -25.0f64..25.0, k in 0usize..4) {
        let psi = [0.0, 30.0, 45.0, 90.0][k];
        let d = die(psi);
        let poly = reference_polygon(psi);
        let sd = d.distance([x, y]);
        let reference = distance_to_polyline(&poly, [x, y]);
        // Chord sampling error of the arc and segments is below 1e-3 mm at this density.
        prop_assert!((sd.abs() - reference).abs() < 2e-3, "|d| {} vs {} at ({x}, {y})", sd.abs(), reference);
        if reference > 1e-2 {
            prop_assert_eq!(sd < 0.0, inside_polygon(&poly, [x, y]), "sign at ({}, {})", x, y);
        }
    }

    /// The signed distance is 1-Lipschitz, hence continuous across every segment/arc join.
    #[test]
    fn distance_is_continuous(x in -20.0f64..20.0, y in -20.0f64..20.0, dx in -0.05f64..0.05, dy in -0.05f64..0.05, k in 0usize..4) {
        let d = die([0.0, 30.0, 45.0, 90.0][k]);
        let a = d.distance([x, y]);
        let b = d.distance([x + dx, y + dy]);
        prop_assert!((a - b).abs() <= (dx * dx + dy * dy).sqrt() * (1.0 + 1e-9) + 1e-12);
    }

    /// Closest point lies on the wall and p = closest - distance * normal.
    #[test]
    fn closest_point_and_normal_are_consistent(x in -20.0f64..20.0, y in -20.0f64..20.0, k in 0usize..4) {
        let d = die([0.0, 30.0, 45.0, 90.0][k]);
        let q = d.query([x, y]);
        prop_assert!(d.distance(q.closest).abs() < 1e-9);
        if q.distance.abs() > 1e-9 {
            prop_assert!((q.closest[0] + q.distance * q.normal[0] - x).abs() < 1e-9);
            prop_assert!((q.closest[1] + q.distance * q.normal[1] - y).abs() < 1e-9);
        }
    }
}

#[test]
fn inner_fillet_rounds_the_inner_corner() {
    let r = 2.0;
    let d = Die::new(W, 90f64.to_radians(), 0.0, r);
    // The fillet centre is at (r, r): a point of the former die corner at s > r from it is
    // channel, s - r from the wall; one at s < r is still die.
    let p = [r - 2.5 / 2f64.sqrt(), r - 2.5 / 2f64.sqrt()];
    assert!((d.distance(p) + 0.5).abs() < 1e-12, "{}", d.distance(p));
    let p = [r - 1.0 / 2f64.sqrt(), r - 1.0 / 2f64.sqrt()];
    assert!((d.distance(p) - 1.0).abs() < 1e-12, "{}", d.distance(p));
    assert!(d.distance([0.2, 0.2]) < 0.0, "the sharp corner region is now channel");
    assert!(d.distance([0.0, 5.0]).abs() < 1e-12);
}

const GOOD: &str = include_str!("../../cases/fagan2012-psi45.toml");

fn with(old: &str, new: &str) -> String {
    assert!(GOOD.contains(old), "fixture does not contain {old}");
    GOOD.replacen(old, new, 1)
}

fn error(text: &str) -> String {
    match Case::parse(text, "bad.toml") {
        Ok(_) => panic!("accepted an invalid case:\n{text}"),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("bad.toml"), "message must name the file: {msg}");
            msg
        }
    }
}

#[test]
fn every_case_file_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            ecap_scene::parse_any(&text, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 4);
    for (name, text) in ecap_scene::bundled::CASES {
        let c = ecap_scene::parse_any(text, name).unwrap();
        assert_eq!(c.name(), *name, "bundled name and `name` field differ");
    }
}

const RINGS: &str = include_str!("../../cases/gray2001-rings.toml");

fn rings_error(old: &str, new: &str) -> String {
    assert!(RINGS.contains(old), "fixture does not contain {old}");
    match ecap_scene::RingsCase::parse(&RINGS.replacen(old, new, 1), "rings.toml") {
        Ok(_) => panic!("accepted an invalid rings case: {new}"),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("rings.toml"), "message must name the file: {msg}");
            msg
        }
    }
}

#[test]
fn rings_case_errors_name_the_field_and_reason() {
    let msg = rings_error("inner_radius_mm = 30.0", "inner_radius_mm = 45.0");
    assert!(msg.contains("rings.inner_radius_mm") && msg.contains("not below the outer radius"), "{msg}");
    let msg = rings_error("speed_over_bulk_sound_speed = 0.059", "speed_over_bulk_sound_speed = 1.5");
    assert!(msg.contains("rings.speed_over_bulk_sound_speed"), "{msg}");
    let msg = rings_error("poisson_ratio = 0.3975", "poisson_ratio = 0.5");
    assert!(msg.contains("material.poisson_ratio"), "{msg}");
    let msg = rings_error("spacing_mm = 1.0", "spacing_mm = 4.0");
    assert!(msg.contains("resolution.spacing_mm") && msg.contains("fewer than 4 particles"), "{msg}");
    let msg = rings_error("smoothing_ratio = 1.5", "smoothing_ratio = 3.5");
    assert!(msg.contains("sph.smoothing_ratio"), "{msg}");
    let msg = rings_error("gap_mm = 2.0", "gap_mm = 2.0\nwidth_mm = 3.0");
    assert!(msg.contains("width_mm"), "an unknown field is named: {msg}");
    let msg = rings_error("frames = [0.1,", "frames = [1.5,");
    assert!(msg.contains("rings.frames[0]"), "{msg}");
}

#[test]
fn a_rings_case_is_refused_by_the_ecap_commands_with_what_to_run() {
    let e = ecap_scene::resolve_case("gray2001-rings").unwrap_err().to_string();
    assert!(e.contains("ecap-bench stability gray2001-rings"), "{e}");
    let c = ecap_scene::resolve_any("gray2001-rings").unwrap();
    assert!(matches!(c, ecap_scene::AnyCase::Rings(_)));
    let r = match c {
        ecap_scene::AnyCase::Rings(r) => r,
        _ => unreachable!(),
    };
    // u0 = 0.059 sqrt(K/rho) with K = E / (3 (1 - 2 nu)) = 10 / 0.615 MPa, rho = 1e-12 t/mm³.
    let c0 = (10.0 / (3.0 * (1.0 - 2.0 * 0.3975)) / 1e-12f64).sqrt();
    assert!((r.speed / (0.059 * c0) - 1.0).abs() < 1e-12);
    assert_eq!(r.centres(), [[-41.0, 0.0], [41.0, 0.0]]);
    assert_eq!(r.frame_times.last().copied(), Some(r.file.rings.end_time_s));
}

#[test]
fn resting_start_is_on_the_arc_end_or_the_floor() {
    let c = Case::parse(GOOD, "x").unwrap();
    assert!((c.scene.billet_origin[1] + 5.178).abs() < 5e-4);
    let c = Case::parse(&with("outer_angle_deg = 45.0", "outer_angle_deg = 0.0"), "x").unwrap();
    assert_eq!(c.scene.billet_origin[1], -W);
    let c =
        Case::parse(&with("outer_angle_deg = 45.0", "outer_angle_deg = 20.0\ninner_radius_mm = 0.5"), "x")
            .unwrap();
    let expected = -W / (0.5 * (90f64 + 20.0).to_radians()).tan();
    assert!((c.scene.billet_origin[1] - expected).abs() < 1e-9);
}

#[test]
fn bad_cases_name_the_field_and_reason() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "youngs_modulus_mpa = 124000.0",
            "youngs_modulus_mpa = -1.0",
            &["material.youngs_modulus_mpa", "> 0"],
        ),
        (
            "youngs_modulus_mpa = 124000.0",
            "youngs_modulus_mpa = 124e9",
            &["material.youngs_modulus_mpa", "Pa or GPa"],
        ),
        ("poisson_ratio = 0.33", "poisson_ratio = 0.5", &["material.poisson_ratio", "(-1, 0.5)"]),
        ("poisson_ratio = 0.33", "poisson_ratio = -1.2", &["material.poisson_ratio"]),
        ("[process]", "[contact]\ndie_friction = 1.5\n\n[process]", &["contact.die_friction", "[0, 1]"]),
        (
            "[process]",
            "[contact]\npiston_friction = -0.1\n\n[process]",
            &["contact.piston_friction", "[0, 1]"],
        ),
        ("[process]", "[contact]\ndie_friction = nan\n\n[process]", &["contact.die_friction", "finite"]),
        ("channel_width_mm = 12.5", "channel_width_mm = 0.0", &["die.channel_width_mm"]),
        ("\nwidth_mm = 12.5", "\nwidth_mm = 13.0", &["billet.width_mm", "wider than the channel"]),
        ("outer_angle_deg = 45.0", "outer_angle_deg = 100.0", &["die.outer_angle_deg", "[0, 90]"]),
        ("outer_angle_deg = 45.0", "outer_angle_deg = -5.0", &["die.outer_angle_deg"]),
        ("stroke_mm = 40.0", "stroke_mm = 58.0", &["process.stroke_mm", "longer than the piston can travel"]),
        ("sph_spacing_mm = 0.625", "sph_spacing_mm = 4.0", &["resolution.coarse.sph_spacing_mm", "W/4"]),
        ("fem_element_mm = 0.5 }", "fem_element_mm = 5.0 }", &["resolution.paper.fem_element_mm", "W/4"]),
        ("density_kg_m3 = 8960.0", "density_kg_m3 = 8.96", &["material.density_kg_m3", "g/cm³"]),
        (
            "piston_speed_mm_s = 10000.0",
            "piston_speed_mm_s = 1e6",
            &["process.piston_speed_mm_s", "quasi-static"],
        ),
        (
            "abcd = { from_mm = 15.0, to_mm = 30.0 }",
            "abcd = { from_mm = 30.0, to_mm = 15.0 }",
            &["regions.abcd"],
        ),
        ("yield_stress_mpa = 400.0", "yield_stress_mpa = 400e6", &["material.yield_stress_mpa"]),
        (
            "increment_floor_mm = 0.0625",
            "increment_floor_mm = -0.1",
            &["fem.increment_floor_mm", "zero (none) or positive"],
        ),
    ];
    for (old, new, needles) in cases {
        let msg = error(&with(old, new));
        for n in *needles {
            assert!(msg.contains(n), "`{new}`: message `{msg}` lacks `{n}`");
        }
    }
}

#[test]
fn malformed_files_are_parse_errors_with_the_field() {
    // Unknown field (typo).
    let msg = error(&with("poisson_ratio = 0.33", "poisson_ration = 0.33"));
    assert!(msg.contains("poisson_ration"), "{msg}");
    // Missing field.
    let msg = error(&with("yield_stress_mpa = 400.0\n", ""));
    assert!(msg.contains("yield_stress_mpa"), "{msg}");
    // Wrong type.
    let msg = error(&with("stroke_mm = 40.0", "stroke_mm = \"40 mm\""));
    assert!(msg.contains("stroke_mm") || msg.contains("40 mm"), "{msg}");
    // Broken TOML.
    let msg = error(&with("[die]", "[die"));
    assert!(msg.contains("bad.toml"));
    // A missing file names the path.
    let e = Case::load(std::path::Path::new("/nonexistent/case.toml")).unwrap_err();
    assert!(matches!(e, CaseError::Io { .. }) && e.to_string().contains("/nonexistent/case.toml"));
}

#[test]
fn iwahashi_and_alkorta_reproduce_table_1() {
    let phi = 90f64.to_radians();
    let r3 = |x: f64| (x * 1000.0).round() / 1000.0;
    assert_eq!(r3(iwahashi_strain(phi, 0.0)), 1.155);
    assert_eq!(r3(alkorta_strain(phi, 0.0)), 1.155);
    // Paper Table 1 at psi_eff = 56°: 0.943 (Iwahashi) and 0.917 (Alkorta–Gil Sevillano).
    assert_eq!(r3(iwahashi_strain(phi, 56f64.to_radians())), 0.943);
    assert_eq!(r3(alkorta_strain(phi, 56f64.to_radians())), 0.917);
    // Fully rounded corner: psi / sqrt 3 from both.
    let psi = 90f64.to_radians();
    assert!((iwahashi_strain(phi, psi) - psi / 3f64.sqrt()).abs() < 1e-12);
}

#[test]
fn shear_angle_of_the_sharp_corner_is_26_6_degrees() {
    let gamma = ecap_scene::iwahashi1996::iwahashi_shear(90f64.to_radians(), 0.0);
    assert!((gamma - 2.0).abs() < 1e-12);
    assert!((shear_angle(gamma).to_degrees() - 26.565).abs() < 1e-3);
}

#[test]
fn effective_outer_angle_inverts_the_arc_construction() {
    // An Iwahashi arc of psi ends at d = W - W cot((phi+psi)/2) from the sharp corner.
    let phi = 90f64.to_radians();
    for psi_deg in [10.0, 30.0, 56.0, 80.0] {
        let psi = f64::to_radians(psi_deg);
        let d = W - W / (0.5 * (phi + psi)).tan();
        assert!((effective_outer_angle(W, d, phi).to_degrees() - psi_deg).abs() < 1e-9);
    }
}

#[test]
fn piston_motion_ramps_then_runs_at_the_case_speed() {
    let c = Case::parse(GOOD, "x").unwrap();
    let m = c.scene.piston_motion();
    let (v, tr) = (c.scene.piston_speed, c.scene.ramp_time());
    // The ramp covers `ramp_mm` and lasts 2 ramp / v.
    assert!((tr - 2.0 * c.scene.ramp / v).abs() < 1e-18);
    assert!((m.travel(tr) - c.scene.ramp).abs() < 1e-12);
    assert!((m.velocity(0.5 * tr) - 0.5 * v).abs() < 1e-9);
    assert_eq!(m.velocity(3.0 * tr), v);
    // Travel is the integral of the speed (trapezoid, exact for a piecewise-linear speed).
    let n = 4000;
    let t_end = 4.0 * tr;
    let dt = t_end / n as f64;
    let integral: f64 =
        (0..n).map(|k| 0.5 * (m.velocity(k as f64 * dt) + m.velocity((k + 1) as f64 * dt)) * dt).sum();
    assert!((integral - m.travel(t_end)).abs() < 1e-9 * m.travel(t_end));
    // time_at inverts travel on both branches.
    for t in [0.3 * tr, tr, 2.5 * tr] {
        assert!((m.time_at(m.travel(t)) - t).abs() < 1e-12 * (1.0 + t / tr) * tr);
    }
}

/// Issue 11: the force bounds of SPEC §5.7, labelled exact only for the sharp 90° die.
#[test]
fn issue11_pressure_bounds_of_spec_5_7() {
    use ecap_scene::iwahashi1996::pressure_bound;
    let (phi, s0) = (90f64.to_radians(), 400.0);
    let k = s0 / 3f64.sqrt();
    let sharp = pressure_bound(phi, 0.0, 0.0, s0, 0.0);
    assert!(sharp.exact && (sharp.pressure * W - 5774.0).abs() < 1.0, "{sharp:?}");
    let arc = pressure_bound(phi, 45f64.to_radians(), 0.0, s0, 0.0);
    assert!(!arc.exact && (arc.pressure * W - 4660.0).abs() < 2.0, "SPEC: 4,660 N/mm, {arc:?}");
    let wide = pressure_bound(120f64.to_radians(), 0.0, 0.0, s0, 0.0);
    assert!(!wide.exact && (wide.pressure - 2.0 * k / 3f64.sqrt()).abs() < 1e-9, "2k cot 60°: {wide:?}");
    assert!(!pressure_bound(phi, 0.0, 1.0, s0, 0.0).exact, "a fillet is not the slip-line die");
    assert!(!pressure_bound(phi, 0.0, 0.0, s0, 1860.0).exact, "hardening is not the slip-line billet");
}

#[test]
fn issue12_an_old_tip_tolerance_is_rejected_with_a_pointer_to_tip_depth_w() {
    let old = with("[metrics]\n", "[metrics]\ntip_tolerance_mm = 0.625\n");
    let err = Case::parse(&old, "old.toml").expect_err("retired field");
    match &err {
        CaseError::Invalid { path, field, reason } => {
            assert_eq!(path, "old.toml");
            assert_eq!(field, "metrics.tip_tolerance_mm");
            assert!(reason.contains("metrics.tip_depth_w"), "{reason}");
        }
        e => panic!("expected a field error, got {e}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("metrics.tip_tolerance_mm") && msg.contains("use metrics.tip_depth_w"), "{msg}");
    // The new fields are checked too.
    for (new, needles) in [
        ("tip_depth_w = 0.0", &["metrics.tip_depth_w", "> 0"][..]),
        ("tip_depth_w = 2.5", &["metrics.tip_depth_w", "at most 2"][..]),
    ] {
        let msg = error(&with("tip_depth_w = 0.1", new));
        for n in needles {
            assert!(msg.contains(n), "`{new}`: {msg}");
        }
    }
    let msg = error(&with("front_distance_w = 0.03", "front_distance_w = -0.01"));
    assert!(msg.contains("gate.front_distance_w"), "{msg}");
    // The bundled case states the default depth, 0.1 W = 1.25 mm, and gates on the front too;
    // the front-distance gate is optional.
    let c = Case::parse(GOOD, "good.toml").expect("valid");
    assert_eq!(c.tip_depth_w(), 0.1);
    assert!((c.tip_depth_mm() - 1.25).abs() < 1e-12);
    assert_eq!(c.file.gate.front_distance_w, Some(0.03));
    let c = Case::parse(&with("front_distance_w = 0.03\n", ""), "g.toml").expect("valid");
    assert_eq!(c.file.gate.front_distance_w, None);
}

/// Issue #11 (random dies): below phi = 90° the exit channel's strip reaches past `along = -W`
/// on the exit side of the corner bisector; the die once counted that triangle as die
/// material, a phantom wall that both methods pressed into. The channel near the bisector is
/// inside, and a billet with a square lower face rests with its inner end on the exit's
/// outer wall, at `y0 = -W / sin(phi)`.
#[test]
fn issue11_a_die_below_ninety_degrees_has_no_phantom_wall() {
    for phi_deg in [60.0f64, 75.0, 89.0] {
        let phi = phi_deg.to_radians();
        let d = Die::new(W, phi, 0.0, 0.0);
        let corner = d.geometry().sharp_outer_corner_mm;
        // Just on the exit side of the bisector, near the outer corner.
        let n = d.exit_cross();
        let p = [0.9 * corner[0] + 0.05 * n[0], 0.9 * corner[1] + 0.05 * n[1]];
        assert!(d.contains(p), "phi {phi_deg}: {p:?} near the bisector lies in the channel");
        assert!(d.distance(p) < 0.0, "phi {phi_deg}: signed distance {} at {p:?}", d.distance(p));
        let y0 = ecap_scene::validate::resting_height(&d, W);
        let expected = -W / phi.sin();
        assert!((y0 - expected).abs() < 1e-6 * W, "phi {phi_deg}: rests at {y0} mm, not {expected}");
    }
}

/// Issue 15: `[contact]` reaches the scene; absent, the case is frictionless and its file
/// serialises without the table (so frictionless cache keys stay as they were).
#[test]
fn issue15_friction_coefficients_reach_the_scene() {
    let c = Case::parse(
        &with("[process]", "[contact]\ndie_friction = 0.1\npiston_friction = 0.05\n\n[process]"),
        "f.toml",
    )
    .unwrap();
    assert_eq!((c.scene.die_friction, c.scene.piston_friction), (0.1, 0.05));
    let plain = Case::parse(GOOD, "g.toml").unwrap();
    assert_eq!((plain.scene.die_friction, plain.scene.piston_friction), (0.0, 0.0));
    let text = serde_json::to_string(&plain.file).unwrap();
    assert!(!text.contains("\"contact\""), "a frictionless file serialises without [contact]: {text}");
    assert!(serde_json::to_string(&c.file).unwrap().contains("\"die_friction\":0.1"));
}
