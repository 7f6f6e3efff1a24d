//! The stability study of the colliding rings (Gray, Monaghan & Swift 2001): the case as
//! written and the same collision without artificial stress and without the corrected
//! kernel gradient, each run to its end time or failure, with a verdict, a figure of each
//! run and the rebound and pieces over time.

pub mod figures;
pub mod report;

use crate::studies::run_parallel;
use anyhow::Result;
use ecap_scene::{Progress, RingsCase, SphSettings, Status};
use ecap_sph::rings::{RingsRun, RingsSample};
use indicatif::{ProgressBar, ProgressStyle};
use report::write_report;
use serde::Serialize;
use std::path::Path;

/// Rebound speed ratio below which a ring counts as bounced back (it moves away at more
/// than a third of its impact speed).
pub const REBOUND: f64 = -1.0 / 3.0;

/// Largest-piece fraction below which a ring counts as broken (a tenth of it came off).
pub const BROKEN: f64 = 0.9;

/// One variant of the rings study.
#[derive(Clone, Debug, Serialize)]
pub struct RingsVariant {
    /// Short name (file names and table).
    pub name: String,
    /// What it changes.
    pub description: String,
    /// Its settings.
    pub settings: SphSettings,
}

/// The declared matrix: the case as written, then artificial stress and the gradient
/// correction switched off one at a time and together.
pub fn rings_matrix(case: &RingsCase) -> Vec<RingsVariant> {
    let base = case.sph_settings();
    let with = |name: &str, description: &str, stress: bool, corrected: bool| {
        let mut s = base.clone();
        s.artificial_stress = if stress { base.artificial_stress } else { 0.0 };
        s.gradient_correction = corrected && base.gradient_correction;
        RingsVariant { name: name.into(), description: description.into(), settings: s }
    };
    vec![
        with("baseline", "the case as written (artificial stress on, corrected gradient)", true, true),
        with("no-artificial-stress", "artificial stress off (eps = 0)", false, true),
        with("no-gradient-correction", "plain kernel gradient (no Bonet–Lok correction)", true, false),
        with("plain-sph", "neither: the standard SPH of the tensile-instability literature", false, false),
    ]
}

/// What one variant did.
#[derive(Clone, Debug, Serialize)]
pub struct RingsRow {
    /// The variant.
    pub variant: RingsVariant,
    /// How it ended.
    pub status: Status,
    /// Why it failed (empty when completed).
    pub reason: String,
    /// Particles.
    pub particles: usize,
    /// Time steps.
    pub steps: u64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Time reached over the end time.
    pub time_fraction: f64,
    /// The left ring's centre-of-mass velocity over its impact speed at the end.
    pub final_velocity_ratio: f64,
    /// Kinetic energy at the end over the initial.
    pub final_kinetic_ratio: f64,
    /// Pieces of both rings at the end (2: both whole).
    pub final_pieces: usize,
    /// Most pieces at any sampled time.
    pub max_pieces: usize,
    /// Smallest largest-piece fraction of either ring at any sampled time (1: never broke).
    pub min_largest_piece: f64,
    /// Largest |energy balance residual| at any sampled time.
    pub max_abs_energy_residual: f64,
    /// Whether the rings bounced back (`final_velocity_ratio < REBOUND`).
    pub rebounded: bool,
    /// Whether a ring broke (`min_largest_piece < BROKEN`).
    pub broke: bool,
}

impl RingsRow {
    fn new(variant: RingsVariant, run: &RingsRun) -> RingsRow {
        let last = run.last().copied().unwrap_or(RingsSample {
            time_s: 0.0,
            left_velocity_ratio: 1.0,
            kinetic_ratio: 1.0,
            pieces: 0,
            largest_piece: 1.0,
            energy: Default::default(),
        });
        let min_largest = run.history.iter().map(|s| s.largest_piece).fold(1.0, f64::min);
        RingsRow {
            status: run.status,
            reason: run.reason.clone(),
            particles: run.frames.first().map_or(0, |f| f.position.len()),
            steps: run.steps,
            wall_s: run.wall_s,
            time_fraction: run.time_reached_s / run.end_time_s,
            final_velocity_ratio: last.left_velocity_ratio,
            final_kinetic_ratio: last.kinetic_ratio,
            final_pieces: last.pieces,
            max_pieces: run.max_pieces(),
            min_largest_piece: min_largest,
            max_abs_energy_residual: run.max_abs_energy_residual(),
            rebounded: run.status == Status::Completed && last.left_velocity_ratio < REBOUND,
            broke: min_largest < BROKEN,
            variant,
        }
    }

    /// One-line verdict.
    pub fn verdict(&self) -> String {
        let motion = if self.rebounded { "bounced apart" } else { "did not bounce apart" };
        let shape = if self.broke {
            format!("broke up (a ring's largest piece fell to {:.0} %)", 100.0 * self.min_largest_piece)
        } else if self.max_pieces > 2 {
            format!("stayed whole but shed particles (up to {} pieces)", self.max_pieces)
        } else {
            "stayed whole".to_string()
        };
        match self.status {
            Status::Completed => format!("{motion}, {shape}"),
            _ => {
                format!("failed at {:.0} % of the time: {}; {shape}", 100.0 * self.time_fraction, self.reason)
            }
        }
    }
}

/// A progress bar in microseconds of simulated time.
struct TimeBar(ProgressBar);

impl Progress for TimeBar {
    fn update(&self, reached: f64, total: f64, message: &str) {
        self.0.set_length(total as u64);
        self.0.set_position(reached.max(0.0) as u64);
        self.0.set_message(format!("{reached:.0}/{total:.0} µs {message}"));
    }
}

/// Runs every variant (`jobs` at a time, `threads` in all) and writes the report to `dir`.
pub fn rings_stability(
    case: &RingsCase,
    dir: &Path,
    jobs: usize,
    threads: usize,
    quiet: bool,
) -> Result<Vec<RingsRow>> {
    let matrix = rings_matrix(case);
    let tasks: Vec<Box<dyn FnOnce() -> Result<RingsRun> + Send + '_>> = matrix
        .iter()
        .map(|v| {
            let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(1) };
            bar.set_style(
                ProgressStyle::with_template("{prefix:>24} [{elapsed_precise}] {wide_bar} {msg}")
                    .expect("static template"),
            );
            bar.set_prefix(v.name.clone());
            let settings = v.settings.clone();
            Box::new(move || {
                let bar = TimeBar(bar);
                let run = ecap_sph::rings::run(case, &settings, &bar)?;
                bar.0.finish_and_clear();
                Ok(run)
            }) as Box<dyn FnOnce() -> Result<RingsRun> + Send>
        })
        .collect();
    let runs: Vec<RingsRun> =
        run_parallel(tasks, jobs, (threads / jobs.max(1)).max(1)).into_iter().collect::<Result<_>>()?;
    let rows: Vec<RingsRow> = matrix.into_iter().zip(&runs).map(|(v, r)| RingsRow::new(v, r)).collect();
    write_report(case, &rows, &runs, dir)?;
    Ok(rows)
}
