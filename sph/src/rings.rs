//! Two elastic rings colliding head-on (Gray, Monaghan & Swift 2001): the tensile-instability
//! test. The rings meet, flatten, and — if the scheme is stable in tension — bounce apart
//! whole; the tensile instability shows as the rings breaking into pieces.
//!
//! Both rings are one SPH body (they interact through the kernel, as in GMS 2001). A ring is
//! counted in pieces: particles of the same ring closer than [`LINK_RATIO`] x dx are
//! connected, and a whole ring is one connected piece.

use crate::SphError;
use crate::body::Particles;
use crate::simulation::{Setup, Simulation};
use ecap_scene::{EnergyTerms, Progress, RingsCase, SphSettings, StageTimers, Status, Vec2};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Largest distance between two particles of a piece, in units of dx: a stretched lattice
/// keeps its nearest neighbours within it up to 50 % strain, a crack opens wider.
pub const LINK_RATIO: f64 = 1.5;

/// History samples over the run.
const SAMPLES: usize = 200;

/// The particles at one time.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RingsFrame {
    /// Time, s.
    pub time_s: f64,
    /// Positions, mm (left ring first).
    pub position: Vec<Vec2>,
    /// Pressure `-tr(sigma)/3`, MPa (positive in compression).
    pub pressure: Vec<f64>,
}

/// Integral state at one time.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct RingsSample {
    /// Time, s.
    pub time_s: f64,
    /// The left ring's centre-of-mass x velocity over its initial speed (1 at the start,
    /// negative once it has bounced back).
    pub left_velocity_ratio: f64,
    /// Kinetic energy over the initial kinetic energy.
    pub kinetic_ratio: f64,
    /// Pieces of both rings together (2 when both are whole).
    pub pieces: usize,
    /// The smaller of the two rings' largest-piece fractions of their particles (1 when whole).
    pub largest_piece: f64,
    /// The energy account ([`Simulation::energy`]): the initial kinetic energy and where it went.
    #[serde(default)]
    pub energy: EnergyTerms,
}

/// Everything a rings run produced.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RingsRun {
    /// Completed, or failed with `reason`.
    pub status: Status,
    /// Why it failed (empty when completed).
    pub reason: String,
    /// Particle spacing, mm.
    pub spacing_mm: f64,
    /// Particles of the left ring (they come first).
    pub left: usize,
    /// End time asked for, s.
    pub end_time_s: f64,
    /// Time reached, s.
    pub time_reached_s: f64,
    /// Frames at the case's frame times (and the last state of a failed run).
    pub frames: Vec<RingsFrame>,
    /// Integral history.
    pub history: Vec<RingsSample>,
    /// Wall time, s.
    pub wall_s: f64,
    /// Time steps.
    pub steps: u64,
    /// Per-stage wall time.
    pub stages: StageTimers,
}

impl RingsRun {
    /// The last history sample.
    pub fn last(&self) -> Option<&RingsSample> {
        self.history.last()
    }

    /// Most pieces at any sampled time.
    pub fn max_pieces(&self) -> usize {
        self.history.iter().map(|s| s.pieces).max().unwrap_or(0)
    }

    /// Largest |energy balance residual| at any sampled time (the initial kinetic energy
    /// against kinetic, elastic, viscous, artificial-stress and plastic terms).
    pub fn max_abs_energy_residual(&self) -> f64 {
        self.history.iter().filter_map(|s| s.energy.residual()).map(f64::abs).fold(0.0, f64::max)
    }
}

/// The two rings, moving towards each other at the case's speed, no walls.
pub fn setup(case: &RingsCase, settings: &SphSettings) -> Setup {
    let r = &case.file.rings;
    let dx = settings.spacing_mm;
    let [cl, cr] = case.centres();
    let body = Particles::annulus(cl, r.inner_radius_mm, r.outer_radius_mm, dx).join(Particles::annulus(
        cr,
        r.inner_radius_mm,
        r.outer_radius_mm,
        dx,
    ));
    Setup {
        material: case.material,
        settings: settings.clone(),
        body,
        walls: Vec::new(),
        friction: Vec::new(),
    }
}

/// Runs the collision to the case's end time (or to a failure), on a worker of the current
/// rayon pool (as [`crate::ecap::run_controlled`]: no hand-over per parallel region).
pub fn run(case: &RingsCase, settings: &SphSettings, progress: &dyn Progress) -> Result<RingsRun, SphError> {
    rayon::scope(|_| collide(case, settings, progress))
}

/// The run loop of [`run`].
fn collide(case: &RingsCase, settings: &SphSettings, progress: &dyn Progress) -> Result<RingsRun, SphError> {
    let start = Instant::now();
    let setup = setup(case, settings);
    let n = setup.body.len();
    let left = n / 2;
    let mut sim = Simulation::new(setup)?;
    let u0 = case.speed;
    sim.set_velocity(|x| [if x[0] < 0.0 { u0 } else { -u0 }, 0.0]);
    let kinetic0 = sim.kinetic_energy();
    let link = LINK_RATIO * settings.spacing_mm;
    let t_end = case.file.rings.end_time_s;
    let sample = |sim: &Simulation| {
        let x = sim.positions();
        let (l, r) = (pieces(&x[..left], link), pieces(&x[left..], link));
        let v_left: f64 = sim.velocities()[..left].iter().map(|v| v[0]).sum::<f64>() / left as f64;
        RingsSample {
            time_s: sim.time(),
            left_velocity_ratio: v_left / u0,
            kinetic_ratio: sim.kinetic_energy() / kinetic0,
            pieces: l.count + r.count,
            largest_piece: (l.largest as f64 / left as f64).min(r.largest as f64 / (n - left) as f64),
            energy: sim.energy(),
        }
    };
    let frame = |sim: &Simulation| RingsFrame {
        time_s: sim.time(),
        position: sim.positions().to_vec(),
        pressure: (0..sim.len())
            .map(|a| {
                let s = sim.stress(a);
                -(s[0] + s[1] + s[2]) / 3.0
            })
            .collect(),
    };
    let mut history = vec![sample(&sim)];
    let mut frames = Vec::new();
    let mut next_frame = 0;
    let mut next_sample = 1;
    let mut failure = None;
    let times = &case.frame_times;
    while sim.time() < t_end * (1.0 - 1e-12) {
        let t_sample = t_end * next_sample as f64 / SAMPLES as f64;
        let target = times.get(next_frame).copied().unwrap_or(t_end).min(t_sample);
        if let Err(f) = sim.step(target - sim.time()) {
            failure = Some(f);
            break;
        }
        let t = sim.time();
        if t >= t_sample * (1.0 - 1e-12) {
            history.push(sample(&sim));
            next_sample += 1;
            progress.update(1e6 * t, 1e6 * t_end, "colliding");
        }
        while next_frame < times.len() && t >= times[next_frame] * (1.0 - 1e-12) {
            frames.push(frame(&sim));
            next_frame += 1;
        }
    }
    let (status, reason) = match failure {
        Some(f) => {
            history.push(sample(&sim));
            frames.push(frame(&sim));
            (Status::Failed, f.reason)
        }
        None => (Status::Completed, String::new()),
    };
    progress.update(1e6 * sim.time(), 1e6 * t_end, "done");
    Ok(RingsRun {
        status,
        reason,
        spacing_mm: settings.spacing_mm,
        left,
        end_time_s: t_end,
        time_reached_s: sim.time(),
        frames,
        history,
        wall_s: start.elapsed().as_secs_f64(),
        steps: sim.steps(),
        stages: sim.stage_timers(),
    })
}

/// Connected pieces of a point set under links shorter than `link`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pieces {
    /// Number of pieces.
    pub count: usize,
    /// Points in the largest piece.
    pub largest: usize,
}

/// The connected pieces of `x` (union–find over a cell grid of size `link`).
pub fn pieces(x: &[Vec2], link: f64) -> Pieces {
    if x.is_empty() {
        return Pieces { count: 0, largest: 0 };
    }
    let cell = |p: Vec2| ((p[0] / link).floor() as i64, (p[1] / link).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = std::collections::HashMap::new();
    for (i, &p) in x.iter().enumerate() {
        grid.entry(cell(p)).or_default().push(i);
    }
    let mut parent: Vec<usize> = (0..x.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let l2 = link * link;
    for (i, &p) in x.iter().enumerate() {
        let (cx, cy) = cell(p);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let Some(others) = grid.get(&(cx + dx, cy + dy)) else { continue };
                for &j in others.iter().filter(|&&j| j > i) {
                    let d = [x[j][0] - p[0], x[j][1] - p[1]];
                    if d[0] * d[0] + d[1] * d[1] < l2 {
                        let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                        if a != b {
                            parent[a.max(b)] = a.min(b);
                        }
                    }
                }
            }
        }
    }
    let mut size = vec![0usize; x.len()];
    for i in 0..x.len() {
        let r = root(&mut parent, i);
        size[r] += 1;
    }
    Pieces {
        count: size.iter().filter(|&&s| s > 0).count(),
        largest: size.iter().copied().max().unwrap_or(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cut_ring_is_in_two_pieces() {
        let ring = Particles::annulus([0.0, 0.0], 3.0, 4.0, 0.25).positions;
        assert_eq!(pieces(&ring, 0.375).count, 1);
        // Remove two radial strips (|y| < 0.5 on both sides): two halves remain.
        let cut: Vec<Vec2> = ring.iter().copied().filter(|p| p[1].abs() > 0.5).collect();
        let p = pieces(&cut, 0.375);
        assert_eq!(p.count, 2);
        assert_eq!(2 * p.largest, cut.len());
    }
}
