//! The reproduction's own measurements on synthetic states with known answers: the ABCD
//! band's plastic work density (energy balance), the corner's slow-material area, and the
//! work rates from an energy history.

use ecap_bench::studies::reproduce::frame_at;
use ecap_compare::dead_metal::{SLOW, corner_stats};
use ecap_compare::energy_balance::{band_work, history_rates};
use ecap_scene::case::Band;
use ecap_scene::{
    Cost, Discretisation, Frame, HistorySample, Method, Points, RunResult, Status, Surfaces, resolve_case,
};

/// A lattice of `n x m` points of spacing `dx` from `origin`, with eps_p and velocity from closures.
fn frame(
    origin: [f64; 2],
    n: usize,
    m: usize,
    dx: f64,
    eps: impl Fn([f64; 2]) -> f64,
    vel: impl Fn([f64; 2]) -> [f64; 2],
) -> Frame {
    let mut p = Points::default();
    for j in 0..m {
        for i in 0..n {
            let x = [origin[0] + (i as f64 + 0.5) * dx, origin[1] + (j as f64 + 0.5) * dx];
            p.reference.push(x);
            p.position.push(x);
            p.velocity.push(vel(x));
            p.eps_p.push(eps(x));
            p.stress.push([0.0; 4]);
            p.volume.push(dx * dx);
        }
    }
    Frame { stroke_mm: 40.0, stroke_fraction: 1.0, points: p }
}

fn result(frames: Vec<Frame>, history: Vec<HistorySample>) -> RunResult {
    RunResult {
        method: Method::Sph,
        case: "synthetic".into(),
        resolution_mm: 0.5,
        status: Status::Completed,
        reason: String::new(),
        stroke_mm: 40.0,
        stroke_reached_mm: 40.0,
        discretisation: Discretisation::Particles { spacing_mm: 0.5, smoothing_length_mm: 0.65 },
        surfaces: Surfaces::default(),
        frames,
        history,
        cost: Cost::default(),
    }
}

#[test]
fn band_plastic_work_density_is_sigma_eps_plus_half_h_eps_squared() {
    // Strain 1.0 inside the band 15–30 mm above the lower face at y = -12.5, 3.0 outside.
    let lower = -12.5;
    let fr = frame(
        [-12.5, lower],
        25,
        120,
        0.5,
        |x| if (15.0..=30.0).contains(&(x[1] - lower)) { 1.0 } else { 3.0 },
        |_| [0.0; 2],
    );
    let (eps, wp) =
        band_work(&fr, Band { from_mm: 15.0, to_mm: 30.0 }, lower, 400.0, 1860.0).expect("band has points");
    assert!((eps - 1.0).abs() < 1e-12, "band mean strain {eps}");
    // w_p = sigma_y0 eps + H eps^2 / 2 = 400 + 930 MPa.
    assert!((wp - 1330.0).abs() < 1e-9, "plastic work density {wp}");
    assert!(band_work(&fr, Band { from_mm: 100.0, to_mm: 110.0 }, lower, 400.0, 0.0).is_none());
}

#[test]
fn slow_material_in_the_corner_square_is_counted_by_its_area() -> Result<(), Box<dyn std::error::Error>> {
    let case = resolve_case("fagan2012-psi0")?;
    let w = case.scene.die.width;
    let vp = case.scene.piston_speed;
    // Fill the exit-channel end [-W, 0] x [-W, 0]: the outer quarter of the corner square
    // (x < -0.75 W and y < -0.75 W) at rest, the rest moving at the piston speed.
    let fr = frame(
        [-w, -w],
        40,
        40,
        w / 40.0,
        |_| 1.0,
        |x| {
            if x[0] < -0.75 * w && x[1] < -0.75 * w { [0.01 * SLOW * vp, 0.0] } else { [vp, 0.0] }
        },
    );
    let r = result(vec![fr], Vec::new());
    let st = corner_stats(&r, frame_at(&r, 1.0).expect("frame"), &case);
    let q = 0.25 * w * w;
    assert!((st.material_mm2 - q).abs() < 1e-9 * q, "material {} vs {q}", st.material_mm2);
    assert!((st.slow_mm2 - 0.25 * q).abs() < 1e-9 * q, "slow {} vs {}", st.slow_mm2, 0.25 * q);
    assert!((st.mean_speed - 0.75).abs() < 0.01, "mean speed {}", st.mean_speed);
    Ok(())
}

#[test]
fn work_rates_of_a_constant_force_history() {
    // F = 5000 N/mm throughout, 90 % of the piston work plastic.
    let history: Vec<HistorySample> = (0..=400)
        .map(|k| {
            let u = 0.1 * k as f64;
            HistorySample {
                stroke_mm: u,
                force_n_per_mm: 5000.0,
                kinetic: 0.0,
                plastic_work: 4500.0 * u,
                external_work: 5000.0 * u,
                energy: None,
            }
        })
        .collect();
    let (wp, we) = history_rates(&result(Vec::new(), history)).expect("full history");
    assert!((we - 5000.0).abs() < 1e-6 && (wp - 4500.0).abs() < 1e-6, "rates {wp} {we}");
}
