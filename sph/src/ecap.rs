//! The ECAP run: the billet on the die, pressed by the piston to the case's stroke, with
//! frames, the force and energy history, cost and status in the common result (SPEC §4).

use crate::SphError;
use crate::body::Body;
use crate::checkpoint::{Pressing, SphState};
use crate::simulation::{Setup, Simulation};
use crate::walls::Wall;
use ecap_scene::{
    Control, Cost, Directive, Discretisation, Frame, HistorySample, Method, Outcome, Points, Progress,
    RunResult, Scene, SphSettings, Status, Surfaces, Uncontrolled,
};
use std::time::Instant;

/// History sampling interval in piston travel, mm (a sample at least every 0.05 mm).
pub const HISTORY_INTERVAL_MM: f64 = 0.05;

/// Progress callback interval, steps.
const PROGRESS_EVERY: u64 = 200;

/// Index of the piston in the ECAP wall list (the die is 0).
pub const PISTON: usize = 1;

/// The billet's particle grid at `settings.spacing_mm`.
pub fn billet(scene: &Scene, settings: &SphSettings) -> Body {
    Body::rectangle(scene.billet_origin, scene.billet_width, scene.billet_length, settings.spacing_mm)
}

/// The billet, die and piston of `scene` at `settings.spacing_mm`, with the scene's Coulomb
/// friction at the die walls and the piston face.
pub fn setup(scene: &Scene, settings: &SphSettings) -> Setup {
    let w = scene.die.width;
    let piston = Wall::Plate {
        point: [-0.5 * w, scene.piston_start()],
        normal: [0.0, 1.0],
        motion: scene.piston_motion(),
    };
    Setup {
        material: scene.material,
        settings: settings.clone(),
        body: billet(scene, settings).particles(),
        walls: vec![Wall::Die(scene.die.clone()), piston],
        friction: vec![scene.die_friction, scene.piston_friction],
    }
}

/// The state of `sim` as a frame.
pub fn frame(sim: &Simulation, stroke_mm: f64, stroke_total: f64) -> Frame {
    let n = sim.len();
    Frame {
        stroke_mm,
        stroke_fraction: stroke_mm / stroke_total,
        points: Points {
            reference: sim.reference().to_vec(),
            position: sim.positions().to_vec(),
            velocity: sim.velocities().to_vec(),
            eps_p: sim.plastic_strain().to_vec(),
            stress: (0..n).map(|a| sim.stress(a)).collect(),
            volume: (0..n).map(|a| sim.volume(a)).collect(),
        },
    }
}

/// Presses the billet through the die (the entry point the binary calls).
pub fn run(
    scene: &Scene,
    settings: &SphSettings,
    case: &str,
    progress: &dyn Progress,
) -> Result<RunResult, SphError> {
    match run_controlled(scene, settings, case, progress, &Uncontrolled, None)? {
        Outcome::Finished(r) => Ok(*r),
        Outcome::Stopped => unreachable!("an uncontrolled run does not stop"),
    }
}

/// [`run`] that polls `control` after every step (checkpoint, stop) and starts from `resume`,
/// a state an earlier run of the same scene and settings handed to its control: the result
/// is then bitwise the uninterrupted run's, but for the wall times in its cost.
///
/// The run loop executes on a worker of the current rayon pool, so that the ten parallel
/// regions of a step do not each hand their work to the pool and wait for it (called from
/// outside a pool, each region cost a wake-up of a worker and a sleep of the caller).
pub fn run_controlled(
    scene: &Scene,
    settings: &SphSettings,
    case: &str,
    progress: &dyn Progress,
    control: &dyn Control<SphState>,
    resume: Option<SphState>,
) -> Result<Outcome, SphError> {
    rayon::scope(|_| press(scene, settings, case, progress, control, resume))
}

/// The run loop of [`run_controlled`].
fn press(
    scene: &Scene,
    settings: &SphSettings,
    case: &str,
    progress: &dyn Progress,
    control: &dyn Control<SphState>,
    resume: Option<SphState>,
) -> Result<Outcome, SphError> {
    let start = Instant::now();
    let grid = billet(scene, settings);
    let surfaces = Surfaces { leading_face: grid.lower_face(), boundary: grid.perimeter() };
    let mut sim = Simulation::new(setup(scene, settings))?;
    let stroke = scene.stroke;
    let t_end = scene.piston_motion().time_at(stroke);
    let frame_times: Vec<f64> =
        scene.frames.iter().map(|f| scene.piston_motion().time_at(f * stroke)).collect();
    let sample = |sim: &Simulation, force: f64| HistorySample {
        stroke_mm: sim.wall_travel(PISTON),
        force_n_per_mm: force,
        kinetic: sim.kinetic_energy(),
        plastic_work: sim.plastic_work(),
        external_work: sim.external_work(),
        energy: Some(sim.energy()),
    };
    let mut p = match resume {
        Some(SphState { sim: state, pressing, .. }) => {
            sim.restore(state)?;
            pressing
        }
        None => Pressing {
            frames: Vec::with_capacity(scene.frames.len() + 1),
            history: {
                let mut h = Vec::with_capacity((stroke / HISTORY_INTERVAL_MM) as usize + 16);
                h.push(sample(&sim, 0.0));
                h
            },
            next_frame: 0,
            last_travel: 0.0,
            last_work: 0.0,
            output_s: 0.0,
            wall_s: 0.0,
        },
    };
    let mut failure = None;
    while sim.time() < t_end * (1.0 - 1e-12) {
        let target = frame_times.get(p.next_frame).copied().unwrap_or(t_end).min(t_end);
        if let Err(f) = sim.step(target - sim.time()) {
            failure = Some(f);
            break;
        }
        let t_out = Instant::now();
        let travel = sim.wall_travel(PISTON);
        let at_end = sim.time() >= t_end * (1.0 - 1e-12);
        if travel - p.last_travel >= HISTORY_INTERVAL_MM || at_end {
            // Force averaged over the interval: the piston's work over its travel.
            let work = sim.wall_work(PISTON);
            p.history.push(sample(&sim, (work - p.last_work) / (travel - p.last_travel)));
            (p.last_travel, p.last_work) = (travel, work);
        }
        while p.next_frame < frame_times.len() && sim.time() >= frame_times[p.next_frame] * (1.0 - 1e-12) {
            p.frames.push(frame(&sim, travel, stroke));
            p.next_frame += 1;
        }
        if sim.steps() % PROGRESS_EVERY == 0 {
            progress.update(travel, stroke, "pressing");
        }
        p.output_s += t_out.elapsed().as_secs_f64();
        let directive = control.poll();
        if directive != Directive::Continue {
            let wall_s = p.wall_s + start.elapsed().as_secs_f64();
            let pressing = Pressing { wall_s, ..p.clone() };
            control.checkpoint(&SphState { sim: sim.snapshot(), pressing, stroke_mm: travel });
            if directive == Directive::Stop {
                return Ok(Outcome::Stopped);
            }
        }
    }
    let Pressing { mut frames, history, output_s, wall_s: wall_before, .. } = p;
    let reached = sim.wall_travel(PISTON);
    let (status, reason) = match failure {
        Some(f) => {
            frames.push(frame(&sim, reached, stroke));
            (Status::Failed, f.reason)
        }
        None => (Status::Completed, String::new()),
    };
    progress.update(reached, stroke, "done");
    let mut stages = sim.stage_timers();
    stages.add(ecap_scene::timers::stage::OUTPUT, output_s);
    let n = sim.len() as u64;
    Ok(Outcome::Finished(Box::new(RunResult {
        method: Method::Sph,
        case: case.to_string(),
        resolution_mm: settings.spacing_mm,
        status,
        reason,
        stroke_mm: stroke,
        stroke_reached_mm: reached,
        discretisation: Discretisation::Particles {
            spacing_mm: settings.spacing_mm,
            smoothing_length_mm: sim.smoothing_length(),
        },
        surfaces,
        frames,
        history,
        cost: Cost {
            wall_s: wall_before + start.elapsed().as_secs_f64(),
            steps: sim.steps(),
            iterations: 0,
            linear_iterations: 0,
            factorisations: 0,
            points: n,
            dofs: 2 * n,
            peak_memory_bytes: ecap_scene::timers::peak_memory_bytes(),
            threads: rayon::current_num_threads(),
            stages,
        },
    })))
}
