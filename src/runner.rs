//! Running one method on one case: thread pool, progress bar, result cache, checkpoints
//! ([`crate::checkpoint`]), run outputs.

use crate::checkpoint::{Checkpointer, Found, Resumable};
use anyhow::{Context, Result};
use ecap_scene::io::write_atomic;
use ecap_scene::{Case, Method, Outcome, Progress, RunResult};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// How to run: resolution override, threads, output and cache behaviour.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// SPH spacing or FEM element size in mm (from the named resolution unless overridden).
    pub resolution_mm: f64,
    /// Hide the progress bar.
    pub quiet: bool,
    /// Ignore cached results.
    pub fresh: bool,
    /// Cache folder (`None`: no caching; see [`crate::cache`]).
    pub cache_dir: Option<PathBuf>,
}

/// A progress bar over the piston stroke (hidden when quiet or not a terminal).
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar labelled with the method, drawn unless `quiet`.
    pub fn new(label: &str, total_mm: f64, quiet: bool) -> Self {
        let pb = if quiet { ProgressBar::hidden() } else { ProgressBar::new((total_mm * 1000.0) as u64) };
        pb.set_style(
            ProgressStyle::with_template("{prefix:>4} [{elapsed_precise}] {wide_bar} {msg} (ETA {eta})")
                .expect("static template"),
        );
        pb.set_prefix(label.to_string());
        Bar(pb)
    }

    /// Finishes and clears the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Progress for Bar {
    fn update(&self, reached_mm: f64, total_mm: f64, message: &str) {
        self.0.set_position((reached_mm.max(0.0) * 1000.0) as u64);
        self.0.set_message(format!("{reached_mm:.2}/{total_mm:.1} mm {message}"));
    }
}

/// Runs `method` on `case` (or loads the cached result) in the current rayon pool.
pub fn run_method(case: &Case, method: Method, opts: &RunOptions) -> Result<RunResult> {
    let key = crate::cache::key(case, method, opts.resolution_mm)?;
    if let Some(dir) = &opts.cache_dir
        && !opts.fresh
    {
        match crate::cache::load(dir, &key) {
            crate::cache::Lookup::Hit(result) => {
                if !opts.quiet {
                    eprintln!(
                        "{method}: reusing cached run {}",
                        crate::cache::entry_path(dir, &key).display()
                    );
                }
                return Ok(*result);
            }
            crate::cache::Lookup::Corrupt(why) => {
                eprintln!("{method}: cache entry not trusted, rerunning: {why}");
            }
            crate::cache::Lookup::Miss => {}
        }
    }
    crate::estimate::check_memory(case, method, opts.resolution_mm)?;
    let name = &case.file.name;
    let bar = Bar::new(method.name(), case.scene.stroke, opts.quiet);
    let result = match &opts.cache_dir {
        Some(dir) => run_checkpointed(case, method, opts, dir, &key, &bar)?,
        None => match method {
            Method::Sph => {
                ecap_sph::run(&case.scene, &sph_settings(case, opts), name, &bar).context("SPH run")?
            }
            Method::Fem => {
                ecap_fem::run(&case.scene, &fem_settings(case, opts), name, &bar).context("FEM run")?
            }
        },
    };
    bar.finish();
    if let Some(dir) = &opts.cache_dir
        && result.status != ecap_scene::Status::NotImplemented
    {
        crate::cache::store(dir, &key, case, &result)?;
        crate::checkpoint::remove(dir, &key)?;
    }
    Ok(result)
}

fn sph_settings(case: &Case, opts: &RunOptions) -> ecap_scene::SphSettings {
    let mut s = case.file.sph.clone();
    s.spacing_mm = opts.resolution_mm;
    s
}

fn fem_settings(case: &Case, opts: &RunOptions) -> ecap_scene::FemSettings {
    let mut s = case.file.fem.clone();
    s.element_mm = opts.resolution_mm;
    s
}

/// A cached run under a [`Checkpointer`]: resumed from its checkpoint if there is a trusted
/// one (not with `fresh`), checkpointed at the interval, stopped by SIGTERM or SIGINT with
/// the [`Stopped`] error.
fn run_checkpointed(
    case: &Case,
    method: Method,
    opts: &RunOptions,
    dir: &Path,
    key: &str,
    bar: &Bar,
) -> Result<RunResult> {
    let stop = crate::checkpoint::stop_flag()?;
    let ck = Checkpointer::new(dir, key, method, crate::checkpoint::interval()?, stop.clone());
    if stop.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(anyhow::Error::new(ck.stopped()));
    }
    if opts.fresh {
        crate::checkpoint::remove(dir, key)?;
    }
    let name = &case.file.name;
    let outcome = match method {
        Method::Sph => {
            let resume = resume_state::<ecap_sph::SphState>(dir, key, method, opts.quiet);
            ecap_sph::run_controlled(&case.scene, &sph_settings(case, opts), name, bar, &ck, resume)
                .context("SPH run")?
        }
        Method::Fem => {
            let resume = resume_state::<ecap_fem::FemState>(dir, key, method, opts.quiet);
            ecap_fem::run_controlled(&case.scene, &fem_settings(case, opts), name, bar, &ck, resume)
                .context("FEM run")?
        }
    };
    match outcome {
        Outcome::Finished(r) => Ok(*r),
        Outcome::Stopped => Err(anyhow::Error::new(ck.stopped())),
    }
}

/// The trusted checkpoint of `key`, if any (an untrusted one is reported and ignored).
fn resume_state<S: Resumable>(dir: &Path, key: &str, method: Method, quiet: bool) -> Option<S> {
    match crate::checkpoint::load::<S>(dir, key, method) {
        Found::State(s) => {
            if !quiet {
                eprintln!(
                    "{method}: resuming from its checkpoint at {:.2} mm ({})",
                    s.stroke_mm(),
                    crate::checkpoint::path(dir, key).display()
                );
            }
            Some(*s)
        }
        Found::Corrupt(why) => {
            eprintln!("{method}: checkpoint not trusted, starting afresh: {why}");
            None
        }
        Found::Missing => None,
    }
}

/// Writes a single run's outputs: `summary.json`, `result.json`, `history.csv`.
pub fn write_run_outputs(result: &RunResult, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let summary = serde_json::to_vec_pretty(&result.summary())?;
    write_atomic(&dir.join("summary.json"), &summary)?;
    write_atomic(&dir.join("result.json"), &serde_json::to_vec(result)?)?;
    // The energy audit's columns (N mm/mm; SPH only, empty for the FEM): the terms of
    // `ecap_scene::EnergyTerms` and the balance residual (input - accounted) / input.
    let mut csv = String::from(
        "stroke_mm,force_n_per_mm,kinetic_nmm_per_mm,plastic_work_nmm_per_mm,external_work_nmm_per_mm,\
         elastic_nmm_per_mm,viscous_nmm_per_mm,artificial_stress_nmm_per_mm,contact_stored_nmm_per_mm,\
         contact_dissipated_nmm_per_mm,stress_work_nmm_per_mm,input_nmm_per_mm,energy_residual\n",
    );
    for s in &result.history {
        let audit = s.energy.map_or_else(
            || ",,,,,,,".to_string(),
            |e| {
                let r = e.residual().map_or(String::new(), |r| r.to_string());
                format!(
                    "{},{},{},{},{},{},{},{r}",
                    e.elastic,
                    e.viscous,
                    e.artificial_stress,
                    e.contact_stored,
                    e.contact_dissipated,
                    e.stress_work,
                    e.input
                )
            },
        );
        csv.push_str(&format!(
            "{},{},{},{},{},{audit}\n",
            s.stroke_mm, s.force_n_per_mm, s.kinetic, s.plastic_work, s.external_work
        ));
    }
    write_atomic(&dir.join("history.csv"), csv.as_bytes())?;
    Ok(())
}
