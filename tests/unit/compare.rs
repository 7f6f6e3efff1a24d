//! Unit tests of the comparison metrics, gate and report on synthetic results with known
//! answers (SPEC §5).

use ecap_compare::abcd::abcd_strain;
use ecap_compare::effective_angle::{
    circle_fit_angle, corner_contact, corner_gap_area, effective_outer_angle,
};
use ecap_compare::field::{FieldSampler, field_difference};
use ecap_compare::metrics::{MetricSettings, method_metrics};
use ecap_compare::shear_angle::shear_angle;
use ecap_compare::tip_height::tip_height;
use ecap_compare::{compare_runs, gate, write_report};
use ecap_scene::case::Band;
use ecap_scene::{
    Case, Cost, Discretisation, Frame, HistorySample, Method, Points, RunResult, Status, Surfaces, Vec2,
};

const W: f64 = 12.5;

fn case(name: &str) -> Case {
    ecap_scene::resolve_case(name).expect("bundled case")
}

/// A billet lattice in reference coordinates: SPH particle centres or FEM nodes.
struct Lattice {
    reference: Vec<Vec2>,
    volume: Vec<f64>,
    discretisation: Discretisation,
    surfaces: Surfaces,
}

/// `W x length` billet with lower face at `y0`, spacing `dx`.
fn lattice(method: Method, y0: f64, length: f64, dx: f64) -> Lattice {
    let nx = (W / dx).round() as usize;
    let ny = (length / dx).round() as usize;
    let (cols, rows, off) = match method {
        Method::Sph => (nx, ny, 0.5 * dx),
        Method::Fem => (nx + 1, ny + 1, 0.0),
    };
    let id = |i: usize, j: usize| (j * cols + i) as u32;
    let mut reference = Vec::new();
    let mut volume = Vec::new();
    for j in 0..rows {
        for i in 0..cols {
            reference.push([-W + off + i as f64 * dx, y0 + off + j as f64 * dx]);
            let share =
                |k: usize, n: usize| if method == Method::Fem && (k == 0 || k + 1 == n) { 0.5 } else { 1.0 };
            volume.push(dx * dx * share(i, cols) * share(j, rows));
        }
    }
    let leading_face: Vec<u32> = (0..cols).map(|i| id(i, 0)).collect();
    let mut boundary: Vec<u32> = (0..cols).map(|i| id(i, 0)).collect();
    boundary.extend((1..rows).map(|j| id(cols - 1, j)));
    boundary.extend((0..cols - 1).rev().map(|i| id(i, rows - 1)));
    boundary.extend((1..rows - 1).rev().map(|j| id(0, j)));
    let discretisation = match method {
        Method::Sph => Discretisation::Particles { spacing_mm: dx, smoothing_length_mm: 1.3 * dx },
        Method::Fem => {
            let mut cells = Vec::new();
            for j in 0..rows - 1 {
                for i in 0..cols - 1 {
                    cells.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
            Discretisation::Mesh { element_mm: dx, cells }
        }
    };
    Lattice { reference, volume, discretisation, surfaces: Surfaces { leading_face, boundary } }
}

/// A result whose frame at each stroke maps every reference point through `map`
/// (`-> (position, eps_p)`), with a force history `force(stroke)`.
fn result(
    method: Method,
    lat: &Lattice,
    strokes: &[f64],
    stroke_mm: f64,
    map: &dyn Fn(Vec2, f64) -> (Vec2, f64),
    force: &dyn Fn(f64) -> f64,
) -> RunResult {
    let frames = strokes
        .iter()
        .map(|&s| {
            let (position, eps_p): (Vec<Vec2>, Vec<f64>) = lat.reference.iter().map(|r| map(*r, s)).unzip();
            let n = position.len();
            Frame {
                stroke_mm: s,
                stroke_fraction: s / stroke_mm,
                points: Points {
                    reference: lat.reference.clone(),
                    position,
                    velocity: vec![[1000.0, 0.0]; n],
                    eps_p,
                    stress: vec![[-400.0, -100.0, -250.0, 50.0]; n],
                    volume: lat.volume.clone(),
                },
            }
        })
        .collect();
    let reached = strokes.last().copied().unwrap_or(0.0);
    let history = (0..=400)
        .map(|k| {
            let s = reached * k as f64 / 400.0;
            HistorySample {
                stroke_mm: s,
                force_n_per_mm: force(s),
                kinetic: 1.0,
                plastic_work: 100.0 * s,
                external_work: 0.0,
            }
        })
        .collect();
    let spacing = match &lat.discretisation {
        Discretisation::Particles { spacing_mm, .. } => *spacing_mm,
        Discretisation::Mesh { element_mm, .. } => *element_mm,
    };
    RunResult {
        method,
        case: "synthetic".into(),
        resolution_mm: spacing,
        status: if (reached - stroke_mm).abs() < 1e-9 { Status::Completed } else { Status::Failed },
        reason: if (reached - stroke_mm).abs() < 1e-9 { String::new() } else { "synthetic failure".into() },
        stroke_mm,
        stroke_reached_mm: reached,
        discretisation: lat.discretisation.clone(),
        surfaces: lat.surfaces.clone(),
        frames,
        history,
        cost: Cost {
            wall_s: 1.5,
            steps: 100,
            points: lat.reference.len() as u64,
            threads: 1,
            ..Cost::default()
        },
    }
}

/// Simple shear of amount `gamma` on the plane from the inner to the sharp outer corner of
/// a phi = 90° die (Segal's model): a point moves down the entry channel until it reaches
/// the line y = x, then along the exit channel at the same speed, its cross position
/// given by its entry x. Past the plane it carries PEEQ `eps_past`.
fn segal(gamma: f64, eps_past: f64) -> impl Fn(Vec2, f64) -> (Vec2, f64) {
    move |r: Vec2, s: f64| {
        let (x, y) = (r[0], r[1]);
        if y - s > x { ([x, y - s], 0.0) } else { ([s - y + gamma * x, x], eps_past) }
    }
}

fn const_force(_: f64) -> f64 {
    5000.0
}

#[test]
fn tip_height_of_a_rectangle_with_a_protrusion_is_exact() {
    let c = case("fagan2012-psi45");
    // Face at x = 30 over the lower 9.5 mm, a 1 mm protrusion over the 3 mm next to the inner wall.
    let face = [[30.0, -W], [30.0, -6.0], [30.0, -3.0], [31.0, -3.0], [31.0, -1.0], [31.0, 0.0]];
    let tip = tip_height(&face, &c.scene.die, c.tip_tolerance()).expect("tip");
    assert!((tip.height_mm - 3.0).abs() < 1e-12, "{tip:?}");
    assert!((tip.foremost_mm - 31.0).abs() < 1e-12);
    // A tolerance reaching past the step takes the whole face.
    let all = tip_height(&face, &c.scene.die, 1.5).expect("tip");
    assert!((all.height_mm - W).abs() < 1e-12);
    // Not yet in the exit channel: no tip.
    let entry = [[-W, -1.0], [0.0 - 1e-3, -1.0]];
    assert!(tip_height(&entry, &c.scene.die, 0.625).is_none());
}

#[test]
fn tip_height_of_discrete_faces_interpolates_at_the_tolerance_level() {
    let c = case("fagan2012-psi45");
    let settings = MetricSettings::from_case(&c);
    let dx = 0.5;
    // Rigid billet turned into the exit channel, face at x = 30; the points within 3 mm of
    // the inner wall (cross coordinate c = -y, from the reference x) protrude by 1 mm.
    let rigid = |r: Vec2, _s: f64| {
        let c = -r[0];
        let x = 30.0 + (r[1] - (-W)) + if c < 3.0 - 1e-9 { 1.0 } else { 0.0 };
        ([x, -c], 0.0)
    };
    let y0 = c.scene.billet_origin[1];
    for (method, expected) in [
        // FEM: nodes c = 0..2.5 protrude; the face crosses the level x = 30.375 between
        // c = 2.5 (x 31) and 3.0 (x 30) at t = 0.625: c = 2.8125; height 2.8125 - 0.
        (Method::Fem, 2.8125),
        // SPH: centres c = 0.25..2.75 protrude; crossing between 2.75 and 3.25 at 3.0625;
        // height 3.0625 - 0.25.
        (Method::Sph, 2.8125),
    ] {
        let lat = lattice(method, y0, 20.0, dx);
        let r = result(method, &lat, &[40.0], 40.0, &rigid, &const_force);
        let m = method_metrics(&settings, &r);
        let tip = m.tip.expect("tip");
        assert!((tip.height_mm - expected).abs() < 1e-9, "{method}: {tip:?}");
    }
}

#[test]
fn tip_height_of_a_sheared_face_against_stroke() {
    // Segal's simple shear gamma = 2 tilts the face to slope 1/2: the tip within
    // tolerance t of the foremost point spans t/2 across, once the face is in the exit channel.
    let c = case("fagan2012-psi0");
    let settings = MetricSettings::from_case(&c);
    let lat = lattice(Method::Fem, c.scene.billet_origin[1], 40.0, 0.5);
    let r = result(Method::Fem, &lat, &[5.0, 20.0, 40.0], 40.0, &segal(2.0, 1.0), &const_force);
    let m = method_metrics(&settings, &r);
    assert_eq!(m.tip_vs_stroke.len(), 3);
    for t in &m.tip_vs_stroke {
        let h = t.tip_height_mm.expect("face in the exit channel");
        assert!((h - 0.5 * c.tip_tolerance()).abs() < 1e-9, "{t:?}");
    }
}

/// Boundary loop of a billet in a sharp die whose outer surface follows the Iwahashi arc of
/// outer angle `psi` (centred on the inner corner), counter-clockwise.
fn iwahashi_outline(psi: f64, step: f64) -> Vec<Vec2> {
    let a = 0.5 * (std::f64::consts::FRAC_PI_2 + psi);
    let r = W / a.sin();
    let end = W / a.tan();
    let mut pts = Vec::new();
    let seg = |pts: &mut Vec<Vec2>, p: Vec2, q: Vec2| {
        let n = (((q[0] - p[0]).hypot(q[1] - p[1])) / step).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = k as f64 / n as f64;
            pts.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    };
    seg(&mut pts, [-W, 30.0], [-W, -end]);
    // Arc from (-W, -end) to (-end, -W), polar angle from pi + (pi/2 - a) to 3pi/2 - (pi/2 - a).
    let (t0, t1) = (
        std::f64::consts::PI + (std::f64::consts::FRAC_PI_2 - a),
        1.5 * std::f64::consts::PI - (std::f64::consts::FRAC_PI_2 - a),
    );
    let n = ((r * (t1 - t0)) / step).ceil() as usize;
    for k in 0..n {
        let t = t0 + (t1 - t0) * k as f64 / n as f64;
        pts.push([r * t.cos(), r * t.sin()]);
    }
    seg(&mut pts, [-end, -W], [30.0, -W]);
    seg(&mut pts, [30.0, -W], [30.0, 0.0]);
    seg(&mut pts, [30.0, 0.0], [0.0, 0.0]);
    seg(&mut pts, [0.0, 0.0], [0.0, 30.0]);
    seg(&mut pts, [0.0, 30.0], [-W, 30.0]);
    pts
}

#[test]
fn an_outline_on_an_iwahashi_arc_gives_its_angle() {
    let c = case("fagan2012-psi0");
    let die = &c.scene.die;
    let psi = 56f64.to_radians();
    let outline = iwahashi_outline(psi, 0.02);
    assert!(ecap_compare::geometry::signed_area(&outline) > 0.0, "counter-clockwise");
    let contact = corner_contact(&outline, die, 0.005).expect("contact points");
    let psi_eff = effective_outer_angle(&contact, die).to_degrees();
    assert!((psi_eff - 56.0).abs() < 0.1, "psi_eff {psi_eff}");
    // The scene's SPEC formula agrees with the general one at phi = 90°.
    let d = 0.5 * (contact.d_entry_mm + contact.d_exit_mm);
    let spec = ecap_scene::iwahashi1996::effective_outer_angle(W, d, die.phi).to_degrees();
    assert!((spec - psi_eff).abs() < 1e-9);
    let circle = circle_fit_angle(&contact).expect("circle").to_degrees();
    assert!((circle - 56.0).abs() < 0.1, "circle-fit angle {circle}");
    // Gap = kite (inner corner, arc ends, sharp corner) minus the arc's sector.
    let a = 0.5 * (std::f64::consts::FRAC_PI_2 + psi);
    let r = W / a.sin();
    let exact = W * W * (1.0 - 1.0 / a.tan()) - 0.5 * r * r * psi;
    let gap = corner_gap_area(&contact, die);
    assert!((gap - exact).abs() < 0.01 * exact, "gap {gap} vs {exact}");
}

#[test]
fn a_billet_filling_the_die_has_its_outer_angle_and_no_gap() {
    let c = case("fagan2012-psi45");
    let die = &c.scene.die;
    let outline = iwahashi_outline(die.psi, 0.02);
    let contact = corner_contact(&outline, die, 0.005).expect("contact points");
    let psi_eff = effective_outer_angle(&contact, die).to_degrees();
    assert!((psi_eff - 45.0).abs() < 0.1, "psi_eff {psi_eff}");
    assert!(corner_gap_area(&contact, die) < 0.01, "gap {}", corner_gap_area(&contact, die));
}

#[test]
fn a_billet_filling_a_sharp_corner_has_no_gap_for_either_discretisation() {
    // Segal's flow fills the sharp corner; SPH particle centres sit dx/2 inside the walls,
    // and the material surface (centres moved out by dx/2) reaches them.
    let c = case("fagan2012-psi0");
    let settings = MetricSettings::from_case(&c);
    for method in [Method::Sph, Method::Fem] {
        let lat = lattice(method, c.scene.billet_origin[1], 59.75, 0.625);
        let r = result(method, &lat, &[40.0], 40.0, &segal(2.0, 1.0), &const_force);
        let m = method_metrics(&settings, &r);
        let gap = m.corner_gap_mm2.expect("contact points");
        let psi = m.psi_eff_deg.expect("psi_eff");
        assert!(gap < 1e-9, "{method}: gap {gap}");
        assert!(psi.abs() < 1e-9, "{method}: psi_eff {psi}");
    }
    // The offset itself: a unit square moved out by 0.5 is a square of side 2.
    let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let big = ecap_compare::geometry::offset_loop(&sq, 0.5);
    assert!((ecap_compare::geometry::signed_area(&big) - 4.0).abs() < 1e-12);
}

#[test]
fn simple_shear_gamma_gives_the_shear_angle_atan_one_over_gamma() {
    let c = case("fagan2012-psi0");
    let y0 = c.scene.billet_origin[1];
    let band = Band { from_mm: 15.0, to_mm: 30.0 };
    for gamma in [2.0, 1.5] {
        for method in [Method::Sph, Method::Fem] {
            let lat = lattice(method, y0, 59.75, 0.625);
            let r = result(method, &lat, &[40.0], 40.0, &segal(gamma, 1.0), &const_force);
            let s = shear_angle(r.final_frame().unwrap(), &c.scene.die, y0, band, 0.15).expect("rows");
            let expected = (1.0f64 / gamma).atan().to_degrees();
            assert!(
                (s.angle_deg - expected).abs() < 1e-9,
                "{method} gamma {gamma}: {} vs {expected}",
                s.angle_deg
            );
            assert!(s.rows.len() >= 15, "rows {}", s.rows.len());
        }
    }
    // gamma = 2 is the psi = 0 die: 26.57° (Zhu & Lowe).
    assert!(((0.5f64).atan().to_degrees() - 26.565).abs() < 1e-3);
}

#[test]
fn abcd_strain_is_volume_weighted_over_the_band() {
    let c = case("fagan2012-psi0");
    let y0 = c.scene.billet_origin[1];
    let band = c.file.regions.abcd.expect("band");
    // Segal simple shear: the whole band carries Iwahashi's strain for psi = 0.
    let eps = ecap_scene::iwahashi1996::iwahashi_strain(c.scene.die.phi, 0.0);
    let lat = lattice(Method::Sph, y0, 59.75, 0.625);
    let r = result(Method::Sph, &lat, &[40.0], 40.0, &segal(2.0, eps), &const_force);
    let a = abcd_strain(r.final_frame().unwrap(), band, y0, &c.scene.die).expect("band");
    assert!((a.mean - 2.0 / 3f64.sqrt()).abs() < 1e-12);
    assert_eq!(a.fraction_past_corner, 1.0);
    // Weighting: outer half strain 1 at volume 1, inner half strain 2 at volume 3 -> 1.75.
    let mut f = r.final_frame().unwrap().clone();
    for i in 0..f.points.len() {
        let inner = f.points.reference[i][0] > -0.5 * W;
        f.points.eps_p[i] = if inner { 2.0 } else { 1.0 };
        f.points.volume[i] = if inner { 3.0 } else { 1.0 };
    }
    let a = abcd_strain(&f, band, y0, &c.scene.die).expect("band");
    assert!((a.mean - 1.75).abs() < 1e-12, "{}", a.mean);
}

#[test]
fn inhomogeneity_of_a_linear_profile() {
    let c = case("fagan2012-psi0");
    let settings = MetricSettings::from_case(&c);
    let dx = 0.625;
    let lat = lattice(Method::Sph, c.scene.billet_origin[1], 59.75, dx);
    // PEEQ 1 + 0.2 (x + W)/W across the width past the corner: columns at x + W = dx/2 ..
    // W - dx/2, mean 1.1, index 0.2 (1 - dx/W) / 1.1.
    let seg = segal(2.0, 1.0);
    let map = move |r: Vec2, s: f64| {
        let (p, e) = seg(r, s);
        (p, e * (1.0 + 0.2 * (r[0] + W) / W))
    };
    // At 45 mm of stroke the whole band (15-30 mm) is in the exit channel.
    let r = result(Method::Sph, &lat, &[45.0], 45.0, &map, &const_force);
    let m = method_metrics(&settings, &r);
    let inh = m.inhomogeneity.expect("profile");
    assert_eq!(inh.profile.len(), 20);
    assert!((inh.mean - 1.1).abs() < 1e-12);
    assert!((inh.index - 0.2 * (1.0 - dx / W) / 1.1).abs() < 1e-12, "{}", inh.index);
    assert!(inh.cv > 0.0 && inh.cv < inh.index);
}

fn rigid_in_exit(r: Vec2, _s: f64) -> (Vec2, f64) {
    // Rotate the billet rigidly into the exit channel (reference x -> -y, y -> x).
    ([r[1] + 2.0 * W, -(r[0] + W)], 0.5)
}

#[test]
fn identical_fields_differ_by_zero_and_a_known_perturbation_by_its_norm() {
    let c = case("fagan2012-psi0");
    let y0 = c.scene.billet_origin[1];
    let fem = lattice(Method::Fem, y0, 30.0, 0.5);
    let sph = lattice(Method::Sph, y0, 30.0, 0.5);
    let with = |lat: &Lattice, method, f: fn(Vec2) -> f64| {
        let map = move |r: Vec2, s: f64| {
            let (p, _) = rigid_in_exit(r, s);
            (p, f(p))
        };
        result(method, lat, &[40.0], 40.0, &map, &const_force)
    };
    let sampler = |r: &RunResult| FieldSampler::eps_p(r, r.final_frame().unwrap()).expect("sampler");
    let one = with(&fem, Method::Fem, |_| 1.0);
    let d = field_difference(&sampler(&one), &sampler(&one), 0.25, 400_000).expect("common cells");
    assert_eq!(d.l2_rel, 0.0);
    assert_eq!(d.max_abs, 0.0);
    assert!(d.common_cells > 4000, "{}", d.common_cells);
    // Constant perturbation 0.1 of a unit field: relative L2 0.1, max 0.1.
    let shifted = with(&fem, Method::Fem, |_| 1.1);
    let d = field_difference(&sampler(&shifted), &sampler(&one), 0.25, 400_000).unwrap();
    assert!(
        (d.l2_rel - 0.1).abs() < 1e-12 && (d.max_abs - 0.1).abs() < 1e-12,
        "{d:?}",
        d = (d.l2_rel, d.max_abs)
    );
    // A linear perturbation 0.2 t, t in [0, 1] along the billet (exact in bilinear
    // elements): relative L2 = 0.2 sqrt(mean t²) -> 0.2/sqrt3 on a fine grid.
    assert_eq!(y0, -W, "psi = 0: the billet rests on the exit floor");
    let ramp = with(&fem, Method::Fem, |p| 1.0 + 0.2 * (p[0] - W) / 30.0);
    let d = field_difference(&sampler(&ramp), &sampler(&one), 0.25, 400_000).unwrap();
    assert!((d.l2_rel - 0.2 / 3f64.sqrt()).abs() < 0.002, "{}", d.l2_rel);
    // SPH Shepard interpolation reproduces a constant exactly and a linear field closely.
    let sph_one = with(&sph, Method::Sph, |_| 1.0);
    let d = field_difference(&sampler(&sph_one), &sampler(&one), 0.25, 400_000).unwrap();
    assert!(d.l2_rel < 1e-12, "{}", d.l2_rel);
    let lin = |p: Vec2| 0.5 + 0.02 * p[0] - 0.01 * p[1];
    let d = field_difference(
        &sampler(&with(&sph, Method::Sph, lin)),
        &sampler(&with(&fem, Method::Fem, lin)),
        0.25,
        400_000,
    )
    .unwrap();
    assert!(d.l2_rel < 0.01, "{}", d.l2_rel);
}

fn pair(sph_tip_scale: f64, sph_stroke: f64) -> (Case, RunResult, RunResult) {
    let c = case("fagan2012-psi45");
    let y0 = c.scene.billet_origin[1];
    let stroke = c.scene.stroke;
    let strokes: Vec<f64> =
        [0.25, 0.5, 0.75, 1.0].iter().map(|f| f * stroke).filter(|s| *s <= sph_stroke + 1e-9).collect();
    let force = |s: f64| if s < 20.0 { 6000.0 * s / 20.0 } else { 4500.0 };
    let fem_lat = lattice(Method::Fem, y0, 59.75, 0.625);
    let sph_lat = lattice(Method::Sph, y0, 59.75, 0.625);
    let eps = ecap_scene::iwahashi1996::iwahashi_strain(c.scene.die.phi, c.scene.die.psi);
    let fem = result(Method::Fem, &fem_lat, &[10.0, 20.0, 30.0, 40.0], stroke, &segal(1.6, eps), &force);
    let seg = segal(1.6 * sph_tip_scale, eps * 1.05);
    let sph = result(Method::Sph, &sph_lat, &strokes, stroke, &seg, &|s| force(s) * 1.04);
    (c, sph, fem)
}

#[test]
fn gate_passes_fails_and_fails_on_a_failed_method() {
    // SPH shears less (gamma / 0.92): its inclined face gives a tip 1/0.92 times the FEM's.
    let (c, sph, fem) = pair(0.92, 40.0);
    let s = compare_runs(&c, &sph, &fem).summary;
    let tip = &s.metrics["tip_height_mm"];
    let (ts, tf) = (tip.sph.unwrap(), tip.fem.unwrap());
    let rel = (ts - tf).abs() / tf;
    assert!((rel - (1.0 / 0.92 - 1.0)).abs() < 1e-9, "synthetic tips {ts} {tf}");
    let ok = gate(&s, 0.25).expect("within 25 %");
    assert!(ok.starts_with("gate passes"), "{ok}");
    let err = gate(&s, rel * 0.5).expect_err("tighter than the difference");
    assert!(err.starts_with("gate fails") && !err.contains('\n'), "{err}");
    assert!(gate(&s, 0.0001).is_err());
    // A failed SPH run fails the gate whatever the tips.
    let (c, sph, fem) = pair(1.0, 20.0);
    let s = compare_runs(&c, &sph, &fem).summary;
    let err = gate(&s, 10.0).expect_err("failed method");
    assert!(err.contains("SPH failed") && err.contains("stroke 20.00 of 40.00"), "{err}");
    // A solver that does not exist fails it too.
    let none = RunResult::not_implemented(Method::Fem, "x", 0.625, 40.0);
    let s = compare_runs(&c, &sph, &none).summary;
    assert!(gate(&s, 10.0).is_err());
    assert!(gate(&s, f64::NAN).unwrap_err().contains("invalid tolerance"));
}

#[test]
fn mean_force_over_the_second_half_and_failed_runs() {
    let (c, sph, fem) = pair(1.0, 40.0);
    let s = compare_runs(&c, &sph, &fem).summary;
    let f = &s.metrics["mean_force_n_per_mm"];
    assert!((f.fem.unwrap() - 4500.0).abs() < 1e-9);
    assert!((f.sph.unwrap() - 4680.0).abs() < 1e-9);
    assert!((f.rel_diff.unwrap() - 0.04).abs() < 1e-12);
    let (c, sph, fem) = pair(1.0, 20.0);
    let s = compare_runs(&c, &sph, &fem).summary;
    let f = &s.metrics["mean_force_n_per_mm"];
    assert!(f.sph.is_none() && f.rel_diff.is_none() && f.fem.is_some());
    // The failed run still gets what its last frame allows.
    assert!(s.metrics["tip_height_mm"].sph.is_some());
    assert!(s.metrics["tip_height_mm"].rel_diff.is_none());
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ecap-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn report_writes_every_file_with_real_content() {
    let (c, sph, fem) = pair(1.0, 40.0);
    let dir = scratch("report");
    let summary = write_report(&c, &sph, &fem, &dir).expect("report");
    for f in [
        "report.md",
        "summary.json",
        "metrics.csv",
        "force_history.csv",
        "leading_face.csv",
        "tip_height_vs_stroke.csv",
        "sph_final.vtu",
        "fem_final.vtu",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    for fig in ecap_compare::report::FIGURES {
        let png = std::fs::read(dir.join(format!("{fig}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{fig}");
        assert!(png.len() > 15_000, "{fig}.png only {} bytes", png.len());
        let svg = std::fs::read_to_string(dir.join(format!("{fig}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text") && svg.matches("<polyline").count() >= 2,
            "{fig}.svg"
        );
    }
    let svg = std::fs::read_to_string(dir.join("fig2_strain_fields.svg")).unwrap();
    assert!(svg.matches("<rect").count() > 2000, "strain map cells");
    assert!(svg.contains("PEEQ"));
    // No temporary file is left behind.
    for e in std::fs::read_dir(&dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.contains(".tmp-"), "left {n}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for m in [
        "tip_height_mm",
        "abcd_strain",
        "psi_eff_deg",
        "corner_gap_mm2",
        "shear_angle_deg",
        "mean_force_n_per_mm",
        "field_l2_rel",
        "inhomogeneity",
    ] {
        let e = &json["metrics"][m];
        for k in ["sph", "fem", "rel_diff"] {
            assert!(e.get(k).is_some(), "metrics.{m}.{k}");
        }
        assert!(e["sph"].is_number() && e["fem"].is_number(), "metrics.{m}: {e}");
    }
    assert_eq!(json["metrics"]["tip_height_mm"]["paper"]["fem"], 2.6);
    assert_eq!(json["runs"]["sph"]["status"], "completed");
    assert_eq!(json["runs"]["fem"]["method"], "fem");
    assert!(json["metrics"]["abcd_strain"]["analytic"].is_number());
    let back: ecap_compare::ComparisonSummary = serde_json::from_value(json).unwrap();
    assert_eq!(back.gate, summary.gate);
    assert_eq!(back.runs.sph.status, summary.runs.sph.status);
    let keys = |s: &ecap_compare::ComparisonSummary| s.metrics.keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&back), keys(&summary));
    let vtu = std::fs::read_to_string(dir.join("fem_final.vtu")).unwrap();
    let cells = match &fem.discretisation {
        Discretisation::Mesh { cells, .. } => cells.len(),
        _ => unreachable!(),
    };
    assert!(
        vtu.contains(&format!("NumberOfPoints=\"{}\" NumberOfCells=\"{cells}\"", fem.frames[3].points.len()))
    );
    assert!(vtu.contains("Name=\"velocity\" NumberOfComponents=\"3\""));
    let vtu = std::fs::read_to_string(dir.join("sph_final.vtu")).unwrap();
    let n = sph.frames.last().unwrap().points.len();
    assert!(vtu.contains(&format!("NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\"")));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## Metrics") && md.contains("![fig3_front_end](fig3_front_end.png)"));
    // ECAP_KEEP_REPORT=1 keeps the folder for looking at the figures.
    if std::env::var_os("ECAP_KEEP_REPORT").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    } else {
        eprintln!("report kept in {}", dir.display());
    }
}

#[test]
fn report_of_a_failed_and_a_missing_method_still_has_their_sections() {
    let (c, sph, _) = pair(1.0, 20.0);
    let fem = RunResult::not_implemented(Method::Fem, "fagan2012-psi45", 0.625, 40.0);
    let dir = scratch("failed");
    let s = write_report(&c, &sph, &fem, &dir).expect("report");
    assert!(!s.gate.pass);
    assert!(s.metrics["tip_height_mm"].sph.is_some());
    assert!(s.metrics["tip_height_mm"].fem.is_none());
    assert!(s.metrics["field_l2_rel"].rel_diff.is_none());
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("status: **failed**") && md.contains("synthetic failure"));
    assert!(md.contains("status: **not implemented**") && md.contains("stroke reached: 0.000 of 40.000 mm"));
    assert!(md.contains("metrics at the stroke reached"));
    assert!(dir.join("sph_final.vtu").is_file() && !dir.join("fem_final.vtu").exists());
    assert!(dir.join("fig2_strain_fields.png").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn figure_lines_are_clipped_to_the_chart_and_circles_fit_exactly() {
    use ecap_compare::figures::clip_polyline;
    // In, out through the right edge; the next segment misses the box; the last comes
    // back in through the top at x = 0.5 - 1/5 (slope 5).
    let runs = clip_polyline(&[(0.5, 0.5), (2.0, 0.5), (0.5, 2.0), (0.25, 0.75)], [0.0, 0.0], [1.0, 1.0]);
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0], vec![(0.5, 0.5), (1.0, 0.5)]);
    assert!((runs[1][0].0 - 0.3).abs() < 1e-12 && (runs[1][0].1 - 1.0).abs() < 1e-12, "{runs:?}");
    assert_eq!(runs[1][1], (0.25, 0.75));
    assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], [0.0, 0.0], [1.0, 1.0]).is_empty());
    let pts: Vec<Vec2> = (0..7)
        .map(|k| {
            let t = 0.3 + 0.1 * k as f64;
            [1.0 + 2.0 * t.cos(), -3.0 + 2.0 * t.sin()]
        })
        .collect();
    let (c, r) = ecap_compare::geometry::fit_circle(&pts).expect("circle");
    assert!((c[0] - 1.0).abs() < 1e-9 && (c[1] + 3.0).abs() < 1e-9 && (r - 2.0).abs() < 1e-9, "{c:?} {r}");
}

#[test]
fn outline_tip_spans_the_loop_start() {
    // A closed rectangle 10 x 12.5 in the exit channel whose loop starts on its front face:
    // the whole front (12.5 mm) lies within the tolerance of the foremost point.
    let c = case("fagan2012-psi45");
    let rect = [[35.0, -6.0], [35.0, 0.0], [25.0, 0.0], [25.0, -W], [35.0, -W]];
    let tip = ecap_compare::tip_height::outline_tip_height(&rect, &c.scene.die, 0.625).expect("tip");
    assert!((tip.height_mm - W).abs() < 1e-12, "{tip:?}");
}
