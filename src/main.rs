//! `ecap-bench`: equal channel angular pressing of a plane-strain billet through SPH and
//! an implicit FEM reference, side by side.

use ecap_bench::plan::Needed;
use ecap_bench::runner;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use ecap_scene::{AnyCase, Case, CaseError, Method, ResolutionName, RingsCase, Status};
use std::path::PathBuf;
use std::process::ExitCode;

/// ECAP (equal channel angular pressing) benchmark: one plane-strain scene, a production
/// SPH solver and an implicit updated-Lagrangian FEM reference, compared against each
/// other, the paper (Fagan et al. 2012) and the analytical formulas.
///
/// CASE is a path to a TOML case file or the name of a bundled case (`ecap-bench cases`).
/// Exit codes: 0 success, 1 a run or gate that failed, 2 bad usage or bad input.
#[derive(Parser, Debug)]
#[command(name = "ecap-bench", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum MethodArg {
    /// Smoothed particle hydrodynamics (explicit, mesh-free).
    Sph,
    /// Implicit finite elements (F-bar quadrilaterals, Newton–Raphson).
    Fem,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Sph => Method::Sph,
            MethodArg::Fem => Method::Fem,
        }
    }
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ResolutionArg {
    /// The case's fast resolution (CI, default).
    Coarse,
    /// The paper's resolution (SPH 0.25 mm, FEM 0.5 mm).
    Paper,
}

impl From<ResolutionArg> for ResolutionName {
    fn from(r: ResolutionArg) -> ResolutionName {
        match r {
            ResolutionArg::Coarse => ResolutionName::Coarse,
            ResolutionArg::Paper => ResolutionName::Paper,
        }
    }
}

/// Options shared by every command that runs a solver.
#[derive(clap::Args, Debug, Clone)]
struct RunArgs {
    /// Named resolution from the case file.
    #[arg(long, value_enum, default_value = "coarse")]
    resolution: ResolutionArg,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bars (for CI logs).
    #[arg(long)]
    quiet: bool,
}

/// Options of the studies, which run many independent solver runs.
#[derive(clap::Args, Debug, Clone)]
struct StudyArgs {
    /// Independent runs at once (the threads are shared among them).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Worker threads in all (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

impl StudyArgs {
    fn threads(&self) -> usize {
        self.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
}

/// Planning a study instead of running it (for a cluster), or running what is missing.
#[derive(clap::Args, Debug, Clone)]
struct PlanArgs {
    /// Write the runs the study needs to FILE (one JSON object a line) and run none of them.
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// With --plan: also write a SLURM job-array script to FILE and its render job to FILE with
    /// `.render` before the extension.
    #[arg(long, value_name = "FILE", requires = "plan")]
    slurm: Option<PathBuf>,
    /// With --slurm: array tasks running at once.
    #[arg(long, default_value_t = 8)]
    max_parallel: usize,
    /// With --slurm: CPUs per array task.
    #[arg(long, default_value_t = 2)]
    cpus_per_task: usize,
    /// Run the runs that are not in the cache (without it the command lists them and exits 1).
    #[arg(long)]
    run_missing: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List the bundled cases and the user cases under ./cases.
    Cases,
    /// Validate a case and print its derived geometry and discretisation.
    Check {
        /// Case file or bundled case name.
        case: String,
    },
    /// Run one method on a case and write DIR/summary.json, result.json and history.csv.
    Run {
        /// Case file or bundled case name.
        case: String,
        /// Which solver.
        #[arg(long, value_enum)]
        method: MethodArg,
        /// Override the resolution: SPH spacing or FEM element size, mm.
        #[arg(long)]
        resolution_mm: Option<f64>,
        /// Output folder (default: out/<case>/runs/<method>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Run both methods (reusing cached runs), compute every metric and write the report
    /// (report.md, figures, summary.json, CSV, VTU) to out/<case>/<resolution>/.
    Compare {
        /// Case file or bundled case name.
        case: String,
        /// Report folder (default: out/<case>/<resolution>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Rerun both methods even if a cached result matches.
        #[arg(long)]
        fresh: bool,
        #[command(flatten)]
        run: RunArgs,
    },
    /// The CI gate: compare (cached), then exit 0 when |tip_SPH - tip_FEM| / tip_FEM is
    /// within the tolerance, 1 with a one-line reason when not or when a method failed.
    Gate {
        /// Case file or bundled case name.
        case: String,
        /// Largest allowed relative difference (default: the case's `gate.tip_height_rel_tolerance`).
        #[arg(long)]
        tolerance: Option<f64>,
        /// Report folder (default: out/<case>/<resolution>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Speed against accuracy: each method at each rung of the case's resolution ladders;
    /// charts of error against wall time, observed orders, a table (out/<case>/sweep/).
    Sweep {
        /// Case file or bundled case name.
        case: String,
        /// Methods to sweep.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "sph,fem")]
        methods: Vec<MethodArg>,
        /// SPH ladder in mm, comma separated (default: the case's `resolution.sph_ladder_mm`).
        #[arg(long, value_delimiter = ',')]
        sph_ladder: Option<Vec<f64>>,
        /// FEM ladder in mm, comma separated (default: the case's `resolution.fem_ladder_mm`).
        #[arg(long, value_delimiter = ',')]
        fem_ladder: Option<Vec<f64>>,
        /// Output folder (default: out/<case>/sweep).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        study: StudyArgs,
        #[command(flatten)]
        planning: PlanArgs,
    },
    /// Reproduce a paper: run its bundled cases through both methods (cached), write each
    /// case's report and the reproduction report <out>/<paper>/report.md with figures.
    Reproduce {
        /// The paper.
        #[arg(value_parser = ["fagan2012"])]
        paper: String,
        /// Rerun every method even if a cached result matches.
        #[arg(long)]
        fresh: bool,
        /// Reports root: writes <out>/fagan2012/ and <out>/<case>/ (default: out).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        #[command(flatten)]
        run: RunArgs,
        #[command(flatten)]
        planning: PlanArgs,
    },
    /// Where each method fails: a declared matrix of variants (SPH without artificial
    /// stress or viscosity, CFL x2 and x4, W/6 spacing; FEM plain Q4, sharp corner,
    /// increments x10, penalty x0.01), each run to completion or failure. On the rings case
    /// (gray2001-rings): the collision with and without artificial stress and gradient correction.
    Stability {
        /// Case file or bundled case name.
        case: String,
        /// Output folder (default: out/<case>/stability).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        study: StudyArgs,
        #[command(flatten)]
        planning: PlanArgs,
    },
    /// Run line INDEX of a plan (written by a study's --plan) into the cache: one array task.
    RunPlan {
        /// The plan file.
        plan: PathBuf,
        /// Line number, from 0.
        #[arg(long)]
        index: usize,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// The run cache ($ECAP_BENCH_CACHE, default out/cache): list its entries or prune the
    /// ones no current solver source can produce.
    Cache {
        #[command(subcommand)]
        action: CacheAction,
    },
}

#[derive(Subcommand, Debug)]
enum CacheAction {
    /// Key, case, method, resolution, status, wall time and size of every entry.
    List,
    /// Remove entries whose solver revision or schema is not this binary's, and unreadable ones.
    Prune,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.chain().any(|c| {
                c.downcast_ref::<CaseError>().is_some()
                    || c.downcast_ref::<ecap_bench::estimate::TooLarge>().is_some()
            }) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn set_threads(n: Option<usize>) -> Result<()> {
    if let Some(n) = n {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("setting up the thread pool")?;
    }
    Ok(())
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Compare { case, out, fresh, run } => {
            let case = ecap_scene::resolve_case(&case)?;
            set_threads(run.threads)?;
            let dir = report_dir(&case, out, run.resolution);
            let summary = compare(&case, &run, &dir, fresh)?;
            println!("report: {}", dir.join("report.md").display());
            println!("gate: {}", summary.gate.message);
            let completed =
                [&summary.runs.sph, &summary.runs.fem].iter().all(|r| r.status == Status::Completed);
            Ok(if completed { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        Command::Gate { case, tolerance, out, run } => {
            let case = ecap_scene::resolve_case(&case)?;
            if let Some(t) = tolerance
                && !(t.is_finite() && t >= 0.0)
            {
                return Err(anyhow::Error::new(CaseError::Invalid {
                    path: "--tolerance".into(),
                    field: "tolerance".into(),
                    reason: format!("must be a finite fraction >= 0, got {t}"),
                }));
            }
            set_threads(run.threads)?;
            let dir = report_dir(&case, out, run.resolution);
            let summary = compare(&case, &run, &dir, false)?;
            let tol = tolerance.unwrap_or(case.file.gate.tip_height_rel_tolerance);
            match ecap_compare::gate::gate(&summary, tol, case.file.gate.front_distance_w) {
                Ok(msg) => {
                    println!("{msg}");
                    Ok(ExitCode::SUCCESS)
                }
                Err(msg) => {
                    println!("{msg}");
                    Ok(ExitCode::from(1))
                }
            }
        }
        Command::Sweep { case, methods, sph_ladder, fem_ladder, out, study, planning } => {
            let case = ecap_scene::resolve_case(&case)?;
            let mut ladders = Vec::new();
            for m in methods {
                let m = Method::from(m);
                let ladder = match m {
                    Method::Sph => {
                        sph_ladder.clone().unwrap_or_else(|| case.file.resolution.sph_ladder_mm.clone())
                    }
                    Method::Fem => {
                        fem_ladder.clone().unwrap_or_else(|| case.file.resolution.fem_ladder_mm.clone())
                    }
                };
                if ladder.is_empty() {
                    return Err(anyhow::Error::new(CaseError::Invalid {
                        path: case.origin.clone(),
                        field: format!("resolution.{}_ladder_mm", if m == Method::Sph { "sph" } else { "fem" }),
                        reason: "the case has no ladder for this method (give one with --sph-ladder / --fem-ladder)".into(),
                    }));
                }
                if let Some(bad) = ladder.iter().find(|&&h| !(h > 0.0 && h <= case.scene.billet_width / 4.0))
                {
                    return Err(anyhow::Error::new(CaseError::Invalid {
                        path: "--ladder".into(),
                        field: m.name().into(),
                        reason: format!("{bad} mm is not in (0, W/4]"),
                    }));
                }
                ladders.push((m, ladder));
            }
            let needed: Vec<Needed> = ladders
                .iter()
                .flat_map(|(m, l)| {
                    l.iter().map(|&h| Needed { case: case.clone(), method: *m, resolution_mm: h })
                })
                .collect();
            if let Some(code) = plan_or_check(&needed, &planning, &case.file.name)? {
                return Ok(code);
            }
            let dir = out.unwrap_or_else(|| out_root().join(&case.file.name).join("sweep"));
            let (sweep, _) = ecap_bench::studies::sweep(
                &case,
                &ladders,
                &ecap_bench::cache::default_dir(),
                study.jobs,
                study.threads(),
                study.quiet,
            )?;
            ecap_bench::study_report::write_sweep(&sweep, &dir)?;
            println!("sweep: {}", dir.join("table.md").display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Stability { case, out, study, planning } => {
            let case = match ecap_scene::resolve_any(&case)? {
                AnyCase::Ecap(c) => *c,
                AnyCase::Rings(rings) => {
                    if planning.plan.is_some() {
                        return Err(anyhow::Error::new(CaseError::Invalid {
                            path: "--plan".into(),
                            field: "plan".into(),
                            reason: "the rings study is four one-minute SPH runs: run it without --plan"
                                .into(),
                        }));
                    }
                    let dir = out.unwrap_or_else(|| out_root().join(&rings.file.name).join("stability"));
                    let rows = ecap_bench::rings_study::rings_stability(
                        &rings,
                        &dir,
                        study.jobs,
                        study.threads(),
                        study.quiet,
                    )?;
                    for r in &rows {
                        println!("{:<24} {}", r.variant.name, r.verdict());
                    }
                    println!("stability: {}", dir.join("table.md").display());
                    return Ok(ExitCode::SUCCESS);
                }
            };
            let needed: Vec<Needed> = ecap_bench::studies::stability_matrix(&case)?
                .into_iter()
                .map(|(v, c)| Needed { case: c, method: v.method, resolution_mm: v.resolution_mm })
                .collect();
            if let Some(code) = plan_or_check(&needed, &planning, &case.file.name)? {
                return Ok(code);
            }
            let dir = out.unwrap_or_else(|| out_root().join(&case.file.name).join("stability"));
            let rows = ecap_bench::studies::stability(
                &case,
                &ecap_bench::cache::default_dir(),
                study.jobs,
                study.threads(),
                study.quiet,
            )?;
            ecap_bench::study_report::write_stability(&case.file.name, &rows, &dir)?;
            println!("stability: {}", dir.join("table.md").display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Reproduce { paper, fresh, out, run, planning } => {
            let needed = ecap_bench::reproduce::needed(run.resolution.into())?;
            if !fresh && let Some(code) = plan_or_check(&needed, &planning, &paper)? {
                return Ok(code);
            }
            set_threads(run.threads)?;
            let opts = ecap_bench::reproduce::Options {
                resolution: run.resolution.into(),
                quiet: run.quiet,
                fresh,
                reports: out,
                cache: ecap_bench::cache::default_dir(),
            };
            let out = ecap_bench::reproduce::reproduce_fagan2012(&opts)?;
            println!("report: {} ({:.0} s)", out.report.display(), out.wall_s);
            Ok(if out.all_completed { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        Command::RunPlan { plan, index, threads, quiet } => {
            let lines = ecap_bench::plan::read_plan(&plan)?;
            let Some(line) = lines.get(index) else {
                return Err(anyhow::Error::new(CaseError::Invalid {
                    path: plan.display().to_string(),
                    field: "--index".into(),
                    reason: format!(
                        "the plan has {} lines (0 to {}), got {index}",
                        lines.len(),
                        lines.len().saturating_sub(1)
                    ),
                }));
            };
            set_threads(threads)?;
            let r = ecap_bench::plan::run_line(line, &ecap_bench::cache::default_dir(), quiet)?;
            println!(
                "{}: {} at {:.2}/{:.1} mm in {:.1} s{}",
                line.describe(),
                r.status.name(),
                r.stroke_reached_mm,
                r.stroke_mm,
                r.cost.wall_s,
                if r.reason.is_empty() { String::new() } else { format!(" ({})", r.reason) }
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Cache { action } => {
            cache_command(action)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Cases => {
            list_cases();
            Ok(ExitCode::SUCCESS)
        }
        Command::Check { case } => {
            match ecap_scene::resolve_any(&case)? {
                AnyCase::Ecap(c) => {
                    print_check(&c);
                    for name in [ResolutionName::Coarse, ResolutionName::Paper] {
                        let r = c.resolution(name);
                        for (method, h) in [(Method::Sph, r.sph_spacing_mm), (Method::Fem, r.fem_element_mm)]
                        {
                            ecap_bench::estimate::check_memory(&c, method, h).with_context(|| {
                                format!(
                                    "{}: resolution.{}",
                                    c.origin,
                                    ecap_bench::reproduce::resolution_word(name)
                                )
                            })?;
                        }
                    }
                }
                AnyCase::Rings(r) => print_check_rings(&r),
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Run { case, method, resolution_mm, out, run } => {
            let case = ecap_scene::resolve_case(&case)?;
            set_threads(run.threads)?;
            let method = Method::from(method);
            let res = case.resolution(run.resolution.into());
            let resolution_mm = resolution_mm.unwrap_or(match method {
                Method::Sph => res.sph_spacing_mm,
                Method::Fem => res.fem_element_mm,
            });
            if !(resolution_mm > 0.0 && resolution_mm <= case.scene.billet_width / 4.0) {
                return Err(anyhow::Error::new(CaseError::Invalid {
                    path: "--resolution-mm".into(),
                    field: "resolution_mm".into(),
                    reason: format!("must be in (0, W/4 = {} mm]", case.scene.billet_width / 4.0),
                }));
            }
            let opts = runner::RunOptions { resolution_mm, quiet: run.quiet, fresh: true, cache_dir: None };
            let result = runner::run_method(&case, method, &opts)?;
            let dir =
                out.unwrap_or_else(|| out_root().join(&case.file.name).join("runs").join(method.name()));
            runner::write_run_outputs(&result, &dir)?;
            let s = result.summary();
            println!(
                "{method} {}: {} at {:.2}/{:.1} mm, {} steps, {:.1} s -> {}",
                case.file.name,
                s.status.name(),
                s.stroke_reached_mm,
                s.stroke_mm,
                s.steps,
                s.wall_s,
                dir.join("summary.json").display()
            );
            match s.status {
                Status::Completed => Ok(ExitCode::SUCCESS),
                Status::Failed | Status::NotImplemented => {
                    eprintln!("{method} run {}: {}", s.status.name(), s.reason);
                    Ok(ExitCode::from(1))
                }
            }
        }
    }
}

/// Where user runs go by default: `out/`, outside the committed `reports/` references.
fn out_root() -> PathBuf {
    PathBuf::from("out")
}

/// A comparison's folder: `out/<case>/<resolution>` unless given.
fn report_dir(case: &Case, out: Option<PathBuf>, resolution: ResolutionArg) -> PathBuf {
    let word = ecap_bench::reproduce::resolution_word(resolution.into());
    out.unwrap_or_else(|| out_root().join(&case.file.name).join(word))
}

/// Runs (or loads) both methods at the named resolution and writes the report.
fn compare(
    case: &Case,
    run: &RunArgs,
    dir: &std::path::Path,
    fresh: bool,
) -> Result<ecap_compare::summary::ComparisonSummary> {
    let res = case.resolution(run.resolution.into());
    let cache_dir = Some(ecap_bench::cache::default_dir());
    let mut results = Vec::new();
    for (method, h) in [(Method::Sph, res.sph_spacing_mm), (Method::Fem, res.fem_element_mm)] {
        let opts =
            runner::RunOptions { resolution_mm: h, quiet: run.quiet, fresh, cache_dir: cache_dir.clone() };
        let r = runner::run_method(case, method, &opts)?;
        if !run.quiet || r.status != Status::Completed {
            eprintln!(
                "{method}: {} at {:.2}/{:.1} mm in {:.1} s{}",
                r.status.name(),
                r.stroke_reached_mm,
                r.stroke_mm,
                r.cost.wall_s,
                if r.reason.is_empty() { String::new() } else { format!(" ({})", r.reason) }
            );
        }
        results.push(r);
    }
    let summary = ecap_compare::report::write_report(
        case,
        &results[0],
        &results[1],
        dir,
        ecap_bench::studies::find_reference(case).as_ref(),
    )
    .with_context(|| format!("writing the report in {}", dir.display()))?;
    Ok(summary)
}

/// `--plan`: writes the plan (and the SLURM scripts) and returns exit 0. Otherwise, when runs
/// are missing from the cache and `--run-missing` is not given, lists them and returns exit 1.
fn plan_or_check(needed: &[Needed], p: &PlanArgs, name: &str) -> Result<Option<ExitCode>> {
    let cache = ecap_bench::cache::default_dir();
    if let Some(path) = &p.plan {
        let lines = ecap_bench::plan::write_plan(path, needed)?;
        let total: f64 = lines.iter().map(|l| l.estimate_s).sum();
        println!("plan: {} ({} runs, ≈ {:.0} CPU-min estimated)", path.display(), lines.len(), total / 60.0);
        if let Some(script) = &p.slurm {
            let abs = |q: &std::path::Path| std::path::absolute(q).map(|a| a.display().to_string());
            let render: Vec<String> =
                render_args().iter().map(|a| ecap_bench::plan::shell_quote(a)).collect();
            let o = ecap_bench::plan::SlurmOptions {
                name: name.to_string(),
                max_parallel: p.max_parallel,
                cpus_per_task: p.cpus_per_task,
                exe: abs(&std::env::current_exe()?)?,
                plan: abs(path)?,
                cache: abs(&cache)?,
                log_dir: abs(&out_root().join("slurm-logs"))?,
                render: render.join(" "),
                workdir: abs(std::path::Path::new("."))?,
            };
            let render_path = render_script_path(script);
            ecap_scene::io::write_atomic(script, ecap_bench::plan::array_script(&lines, &o).as_bytes())?;
            ecap_scene::io::write_atomic(&render_path, ecap_bench::plan::render_script(&o).as_bytes())?;
            std::fs::create_dir_all(&o.log_dir)?;
            println!(
                "slurm: {} (job array) and {} (render job); on the login node:",
                script.display(),
                render_path.display()
            );
            println!("  jid=$(sbatch --parsable {})", script.display());
            println!("  sbatch --dependency=afterok:$jid {}", render_path.display());
        }
        return Ok(Some(ExitCode::SUCCESS));
    }
    if p.run_missing {
        return Ok(None);
    }
    let missing = ecap_bench::plan::missing(needed, &cache)?;
    if missing.is_empty() {
        return Ok(None);
    }
    let total: f64 = missing.iter().map(|l| l.estimate_s).sum();
    eprintln!("{} of {} runs are not in the cache {}:", missing.len(), needed.len(), cache.display());
    for l in &missing {
        eprintln!("  {} (≈ {:.0} s on one thread)", l.describe(), l.estimate_s);
    }
    eprintln!(
        "run them here with --run-missing (≈ {:.0} CPU-min), or write a plan with --plan FILE [--slurm FILE]",
        total / 60.0
    );
    Ok(Some(ExitCode::from(1)))
}

/// `study.sbatch` -> `study.render.sbatch`.
fn render_script_path(script: &std::path::Path) -> PathBuf {
    let stem = script.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = script.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    script.with_file_name(format!("{stem}.render{ext}"))
}

/// This invocation without the planning options: the render job's command.
fn render_args() -> Vec<String> {
    let mut out = Vec::new();
    let mut args = std::env::args().skip(1);
    out.push(
        std::env::current_exe().map(|p| p.display().to_string()).unwrap_or_else(|_| "ecap-bench".into()),
    );
    while let Some(a) = args.next() {
        let (flag, inline) = match a.split_once('=') {
            Some((f, _)) => (f.to_string(), true),
            None => (a.clone(), false),
        };
        match flag.as_str() {
            "--plan" | "--slurm" | "--max-parallel" | "--cpus-per-task" => {
                if !inline {
                    args.next();
                }
            }
            "--run-missing" => {}
            _ => out.push(a),
        }
    }
    if !out.iter().any(|a| a == "--quiet") {
        out.push("--quiet".into());
    }
    out
}

fn cache_command(action: CacheAction) -> Result<()> {
    let dir = ecap_bench::cache::default_dir();
    match action {
        CacheAction::List => {
            let entries = ecap_bench::cache::list(&dir)?;
            println!("cache {} ({} entries)", dir.display(), entries.len());
            println!(
                "{:<32} {:<28} {:<6} {:>7} {:<10} {:>9} {:>9} current",
                "key", "case", "method", "res_mm", "status", "wall_s", "size_kB"
            );
            for l in &entries {
                match &l.entry {
                    Ok(e) => println!(
                        "{:<32} {:<28} {:<6} {:>7} {:<10} {:>9.1} {:>9.0} {}",
                        e.key,
                        e.result.case,
                        e.result.method.name(),
                        e.result.resolution_mm,
                        e.result.status.name(),
                        e.result.cost.wall_s,
                        l.bytes as f64 / 1024.0,
                        if l.current() { "yes" } else { "no (stale source)" }
                    ),
                    Err(why) => println!("{}: unreadable ({why})", l.path.display()),
                }
            }
        }
        CacheAction::Prune => {
            let removed = ecap_bench::cache::prune(&dir)?;
            for p in &removed {
                println!("removed {}", p.display());
            }
            println!("pruned {} entries from {}", removed.len(), dir.display());
        }
    }
    Ok(())
}

fn list_cases() {
    println!("bundled cases:");
    for (name, text) in ecap_scene::bundled::CASES {
        match ecap_scene::parse_any(text, &format!("bundled:{name}")) {
            Ok(c) => println!("  {name:<28} {}", c.description()),
            Err(e) => println!("  {name:<28} INVALID: {e}"),
        }
    }
    let mut user: Vec<_> = std::fs::read_dir("cases")
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter(|p| {
            let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            ecap_scene::bundled::find(&stem).is_none()
        })
        .collect();
    user.sort();
    if !user.is_empty() {
        println!("user cases (./cases):");
        for p in user {
            let parsed = ecap_scene::case::read(&p)
                .and_then(|text| ecap_scene::parse_any(&text, &p.display().to_string()));
            match parsed {
                Ok(c) => println!("  {:<28} {}", p.display(), c.description()),
                Err(e) => println!("  {:<28} INVALID: {e}", p.display()),
            }
        }
    }
}

fn print_check_rings(case: &RingsCase) {
    let f = &case.file;
    let r = &f.rings;
    let s = case.sph_settings();
    let setup = ecap_sph::rings::setup(case, &s);
    println!("case {} ({})", f.name, case.origin);
    println!("  {}", f.description);
    println!(
        "rings: radii {} / {} mm, gap {} mm, each at {:.1} m/s ({} of the bulk sound speed), until {:.0} µs",
        r.inner_radius_mm,
        r.outer_radius_mm,
        r.gap_mm,
        case.speed / 1000.0,
        r.speed_over_bulk_sound_speed,
        1e6 * r.end_time_s
    );
    println!(
        "material: rho {} kg/m³, E {} MPa, nu {} (elastic); P-wave speed {:.0} m/s",
        f.material.density_kg_m3,
        f.material.youngs_modulus_mpa,
        f.material.poisson_ratio,
        case.material.wave_speed() / 1000.0
    );
    println!(
        "SPH: spacing {} mm, {} particles, h/dx {}, {:?}",
        s.spacing_mm,
        setup.body.len(),
        s.smoothing_ratio,
        s.kernel
    );
    println!("run it with: ecap-bench stability {}", f.name);
}

/// `12 s`, `7.5 min`, `2.3 h`.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

fn print_check(case: &Case) {
    let s = &case.scene;
    let g = s.die.geometry();
    let f = &case.file;
    println!("case {} ({})", f.name, case.origin);
    println!("  {}", f.description);
    println!("die");
    println!(
        "  W = {} mm, phi = {}°, psi = {}°, inner fillet {} mm",
        s.die.width, f.die.channel_angle_deg, f.die.outer_angle_deg, s.die.r_inner
    );
    println!("  outer arc radius R = W / sin((phi+psi)/2) = {:.3} mm", g.arc_radius_mm);
    println!(
        "  arc ends ({:.3}, {:.3}) and ({:.3}, {:.3}) mm; sharp outer corner ({:.3}, {:.3}) mm",
        g.arc_end_entry_mm[0],
        g.arc_end_entry_mm[1],
        g.arc_end_exit_mm[0],
        g.arc_end_exit_mm[1],
        g.sharp_outer_corner_mm[0],
        g.sharp_outer_corner_mm[1]
    );
    println!("billet");
    println!(
        "  {} x {} mm, lower face at y0 = {:.3} mm ({}), piston starts at y = {:.3} mm",
        s.billet_width,
        s.billet_length,
        s.billet_origin[1],
        if f.billet.y0_mm.is_some() { "given" } else { "resting on the die" },
        s.piston_start()
    );
    let m = &s.material;
    println!("material");
    println!(
        "  rho = {} kg/m³, E = {} MPa, nu = {}, sigma_y0 = {} MPa, H = {} MPa",
        f.material.density_kg_m3, m.youngs_modulus, m.poisson_ratio, m.yield_stress, m.hardening_modulus
    );
    println!(
        "  G = {:.0} MPa, K = {:.0} MPa, P-wave speed {:.0} m/s",
        m.shear_modulus(),
        m.bulk_modulus(),
        m.wave_speed() / 1000.0
    );
    println!("process");
    println!(
        "  stroke {} mm at {} m/s (ramp {} mm), frames at {:?} of the stroke",
        s.stroke,
        s.piston_speed / 1000.0,
        s.ramp,
        s.frames
    );
    println!("analytical (phi, psi of the die)");
    let (phi, psi) = (s.die.phi, s.die.psi);
    println!(
        "  Iwahashi strain {:.4}, Alkorta-Gil Sevillano (Goforth) strain {:.4}",
        ecap_scene::iwahashi1996::iwahashi_strain(phi, psi),
        ecap_scene::iwahashi1996::alkorta_strain(phi, psi),
    );
    let b = ecap_scene::iwahashi1996::pressure_bound(
        phi,
        psi,
        s.die.r_inner,
        m.yield_stress,
        m.hardening_modulus,
    );
    println!(
        "  pressing pressure {}: {:.1} MPa ({:.0} N/mm), {}{}",
        b.name,
        b.pressure,
        b.pressure * s.die.width,
        if b.exact { "exact (slip-line solution)" } else { "upper bound" },
        if m.hardening_modulus > 0.0 {
            " of the perfectly plastic billet (H > 0 raises the force)"
        } else {
            ""
        }
    );
    for (label, r) in [("coarse", &f.resolution.coarse), ("paper", &f.resolution.paper)] {
        let nx = (s.billet_width / r.sph_spacing_mm).round() as usize;
        let ny = (s.billet_length / r.sph_spacing_mm).round() as usize;
        let h = f.sph.smoothing_ratio * r.sph_spacing_mm;
        let dt = f.sph.cfl * h / (m.wave_speed() + s.piston_speed);
        let steps = s.piston_motion().time_at(s.stroke) / dt;
        let ex = (s.billet_width / r.fem_element_mm).round() as usize;
        let ey = (s.billet_length / r.fem_element_mm).round() as usize;
        println!("resolution {label}");
        println!(
            "  SPH dx = {} mm: {} x {} = {} particles, h = {:.3} mm, dt ≈ {:.3e} s, ≈ {:.0} steps for the stroke",
            r.sph_spacing_mm,
            nx,
            ny,
            nx * ny,
            h,
            dt,
            steps
        );
        println!(
            "  FEM h = {} mm: {} x {} = {} elements, {} nodes, {} dofs",
            r.fem_element_mm,
            ex,
            ey,
            ex * ey,
            (ex + 1) * (ey + 1),
            2 * (ex + 1) * (ey + 1)
        );
        for (method, h) in [(Method::Sph, r.sph_spacing_mm), (Method::Fem, r.fem_element_mm)] {
            let e = ecap_bench::estimate::estimate(case, method, h, 2);
            println!(
                "  {method} estimate on 2 threads: ≈ {} wall, ≈ {:.0} MB peak memory",
                duration(e.wall_s),
                e.memory_bytes / 1e6
            );
        }
    }
    if let Some(b) = &f.regions.abcd {
        println!("regions");
        println!("  ABCD band: {} to {} mm above the initial lower face", b.from_mm, b.to_mm);
    }
    println!(
        "metrics: tip depth {} W = {:.3} mm; gate |tip_SPH - tip_FEM|/tip_FEM <= {}{}",
        case.tip_depth_w(),
        case.tip_depth_mm(),
        f.gate.tip_height_rel_tolerance,
        f.gate.front_distance_w.map_or(String::new(), |t| format!(", mean front distance / W <= {t}"))
    );
    for r in &f.references {
        println!(
            "  reference {} ({}) = {} ± {:.0} %: {}",
            r.metric,
            r.method,
            r.value,
            100.0 * r.tolerance,
            r.source
        );
    }
}
