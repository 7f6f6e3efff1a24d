//! What a run will cost before it starts: points, steps, wall time and memory, from the case
//! and the resolution, calibrated on this project's runs on a 2-core machine (release build).

use ecap_scene::{Case, Method};

/// SPH particle-steps per second per thread (predictor–corrector with the symmetric pair pass:
/// 2.1 M per CPU-second on the coarse case, single thread).
pub const SPH_RATE_PER_THREAD: f64 = 2.0e6;
/// FEM wall time at the calibration size (psi = 45°, 0.5 mm, 3,000 elements: 41 s on 2 threads).
pub const FEM_REFERENCE_S: f64 = 41.0;
/// Elements of the FEM calibration run.
pub const FEM_REFERENCE_ELEMENTS: f64 = 3000.0;
/// FEM wall time grows as elements^1.6 (fitted over the 2, 1 and 0.5 mm rungs).
pub const FEM_COST_EXPONENT: f64 = 1.6;
/// Resident bytes per SPH particle: state, neighbour lists and the kept frames (≈ 2 kB).
pub const SPH_BYTES_PER_POINT: f64 = 2048.0;
/// Resident bytes per FEM element: mesh, quadrature state, the sparse factor and frames (≈ 8 kB).
pub const FEM_BYTES_PER_ELEMENT: f64 = 8192.0;
/// The process without any run: binary, thread pools, report buffers.
pub const BASE_BYTES: f64 = 64e6;

/// A run's estimated cost.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Particles or elements.
    pub points: f64,
    /// SPH time steps (FEM: 0).
    pub steps: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Peak resident memory, bytes.
    pub memory_bytes: f64,
}

/// The cost of `method` on `case` at `resolution_mm` with `threads` threads.
pub fn estimate(case: &Case, method: Method, resolution_mm: f64, threads: usize) -> Estimate {
    let s = &case.scene;
    let points = (s.billet_width / resolution_mm).round().max(1.0)
        * (s.billet_length / resolution_mm).round().max(1.0);
    let threads = threads.max(1) as f64;
    match method {
        Method::Sph => {
            let h = case.file.sph.smoothing_ratio * resolution_mm;
            let dt = case.file.sph.cfl * h / (s.material.wave_speed() + s.piston_speed);
            let steps = s.piston_motion().time_at(s.stroke) / dt;
            Estimate {
                points,
                steps,
                wall_s: points * steps / (SPH_RATE_PER_THREAD * threads.powf(0.9)),
                memory_bytes: BASE_BYTES + SPH_BYTES_PER_POINT * points,
            }
        }
        Method::Fem => Estimate {
            points,
            steps: 0.0,
            wall_s: FEM_REFERENCE_S * (points / FEM_REFERENCE_ELEMENTS).powf(FEM_COST_EXPONENT) * 2.0
                / threads.min(2.0),
            memory_bytes: BASE_BYTES + FEM_BYTES_PER_ELEMENT * points,
        },
    }
}

/// Available memory of this machine, bytes (`MemAvailable` of /proc/meminfo; `None` elsewhere).
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// A run's estimated memory is more than this machine has: the run is refused before it allocates.
#[derive(Debug, thiserror::Error)]
#[error(
    "{method} at {resolution_mm} mm needs an estimated {need:.1} GB ({points:.3e} points) but {available:.1} GB are available: choose a coarser resolution"
)]
pub struct TooLarge {
    /// The method.
    pub method: Method,
    /// The resolution, mm.
    pub resolution_mm: f64,
    /// Points of the run.
    pub points: f64,
    /// Estimated need, GB.
    pub need: f64,
    /// Available, GB.
    pub available: f64,
}

/// Refuses a run whose estimated memory exceeds what is available.
pub fn check_memory(case: &Case, method: Method, resolution_mm: f64) -> Result<(), TooLarge> {
    let e = estimate(case, method, resolution_mm, 1);
    match available_memory() {
        Some(avail) if e.memory_bytes > avail => Err(TooLarge {
            method,
            resolution_mm,
            points: e.points,
            need: e.memory_bytes / 1e9,
            available: avail / 1e9,
        }),
        _ => Ok(()),
    }
}

/// A SLURM time limit for a run estimated at `wall_s`: three times the estimate plus ten
/// minutes (the calibration machine is not the cluster's), in whole minutes.
pub fn time_limit_minutes(wall_s: f64) -> u64 {
    ((3.0 * wall_s + 600.0) / 60.0).ceil() as u64
}
