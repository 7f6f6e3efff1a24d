//! The studies, each in its own folder (runner, report, figures): the resolution sweep, the
//! parameter sweep, the stability matrix, the colliding rings and the paper reproduction; beside
//! them the planning of a study for a cluster and the helpers they share.

pub mod param_sweep;
pub mod plan;
pub mod reproduce;
pub mod rings;
pub mod stability;
pub mod sweep;

use anyhow::{Context, Result};
use ecap_compare::figures::Figure;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Runs `jobs` closures at a time, each in its own rayon pool of `threads_each` threads;
/// results come back in input order.
pub fn run_parallel<T: Send>(
    tasks: Vec<Box<dyn FnOnce() -> Result<T> + Send + '_>>,
    jobs: usize,
    threads_each: usize,
) -> Vec<Result<T>> {
    let jobs = jobs.max(1);
    let n = tasks.len();
    let slots: Vec<std::sync::Mutex<Option<Result<T>>>> =
        (0..n).map(|_| std::sync::Mutex::new(None)).collect();
    let queue = std::sync::Mutex::new(tasks.into_iter().enumerate().collect::<Vec<_>>().into_iter());
    std::thread::scope(|s| {
        for _ in 0..jobs.min(n) {
            s.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads_each.max(1)).build();
                loop {
                    let next = queue.lock().expect("queue lock").next();
                    let Some((i, task)) = next else { break };
                    let out = match &pool {
                        Ok(pool) => pool.install(task),
                        Err(e) => Err(anyhow::anyhow!("thread pool: {e}")),
                    };
                    *slots[i].lock().expect("slot lock") = Some(out);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| m.into_inner().expect("slot").unwrap_or_else(|| Err(anyhow::anyhow!("not run"))))
        .collect()
}

/// A run's status for a report table: "completed", or the status with the stroke reached and
/// the reason.
pub fn status_cell(run: &ecap_scene::RunSummary) -> String {
    if run.status == ecap_scene::Status::Completed {
        "completed".to_string()
    } else {
        format!("{} at {:.1} mm: {}", run.status.name(), run.stroke_reached_mm, run.reason)
    }
}

/// Writes `fig` as `dir/name.png` (atomically: temporary file, then rename).
pub fn render_png(dir: &Path, name: &str, fig: &impl Figure) -> Result<PathBuf> {
    ecap_compare::figures::register_font();
    let path = dir.join(format!("{name}.png"));
    ecap_scene::io::write_atomic_with(&path, |tmp| -> Result<()> {
        let root = BitMapBackend::new(tmp, fig.size()).into_drawing_area();
        fig.draw(&root).map_err(|m| anyhow::anyhow!("drawing {name}: {m}"))?;
        root.present().map_err(|e| anyhow::anyhow!("writing {name}: {e}"))
    })
    .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// A table cell: `v` to `digits` decimals, or a dash when there is none.
pub(crate) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}
