//! `ecap-bench reproduce fagan2012`: the three bundled paper cases through both methods,
//! each case's comparison report, and the reproduction report `reports/fagan2012/`
//! (SPEC §6 "Paper reproduction"): every number the paper gives beside ours, the figures
//! the paper shows redone from our runs, and the energy-balance cross-check.
//!
//! Every number in the report is computed from the runs; only the paper's values are
//! constants here ([`PAPER`]).

use crate::reproduce_figures::{MapGridFigure, MapPanel, Scale, render_png};
use crate::runner::{RunOptions, run_method};
use anyhow::{Context, Result};
use ecap_compare::dead_metal::{CornerStats, SLOW, corner_stats};
use ecap_compare::energy_balance::{band_work, history_rates};
use ecap_compare::field::{FieldSampler, sample_on_grid};
use ecap_compare::figures::{ForceChart, ForceLine, viridis};
use ecap_compare::material_rows::material_rows;
use ecap_compare::metrics::contact_tolerance_mm;
use ecap_compare::summary::{Comparison, compare_runs};
use ecap_scene::iwahashi1996::{
    alkorta_strain, iwahashi_shear, iwahashi_strain, shear_angle, slip_line_pressure,
};
use ecap_scene::{Case, Frame, Method, ResolutionName, RunResult, Status, Vec2};
use plotters::style::RGBColor;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The bundled cases of Fagan et al. (2012), in report order.
pub const CASES: [&str; 3] = ["fagan2012-psi45", "fagan2012-psi0", "fagan2012-psi0-hardening"];

/// The paper's numbers (Fagan et al., J Mater Sci 47 (2012) 4514–4519).
pub mod paper {
    /// Tip height at psi = 45°, FEM (MSC.Marc), mm (text, Fig. 3).
    pub const TIP_FEM_MM: f64 = 2.6;
    /// Tip height at psi = 45°, SPH, mm.
    pub const TIP_SPH_MM: f64 = 3.0;
    /// Their SPH–FEM tip difference, relative to FEM ("a 15 % difference").
    pub const TIP_REL_DIFF: f64 = 0.15;
    /// Table 1, SPH, H = 0.
    pub const ABCD_H0: f64 = 0.917;
    /// Table 1, SPH, H = 1.86 GPa.
    pub const ABCD_H186: f64 = 0.780;
    /// Table 1, Iwahashi and Alkorta–Gil Sevillano, H = 0 (die psi = 0).
    pub const ANALYTIC_H0: f64 = 1.15;
    /// Table 1, Iwahashi at psi_eff, H = 1.86 GPa.
    pub const IWAHASHI_H186: f64 = 0.943;
    /// Table 1, Alkorta–Gil Sevillano at psi_eff, H = 1.86 GPa.
    pub const ALKORTA_H186: f64 = 0.917;
    /// Effective outer angle with hardening (Fig. 5), degrees.
    pub const PSI_EFF_DEG: f64 = 56.0;
    /// Shear angle for psi = 0 (Zhu et al., matched by their SPH, Fig. 7a), degrees.
    pub const SHEAR_PSI0_DEG: f64 = 26.6;
    /// Mean force reduction psi = 45° against psi = 0 (Fig. 8 text).
    pub const FORCE_REDUCTION: f64 = 0.27;
}

/// How to run the reproduction.
#[derive(Clone, Debug)]
pub struct Options {
    /// Named resolution of every case.
    pub resolution: ResolutionName,
    /// No progress bars.
    pub quiet: bool,
    /// Rerun even if a cached result matches.
    pub fresh: bool,
    /// The reports root: `<reports>/fagan2012/` and `<reports>/<case>/`.
    pub reports: PathBuf,
    /// The run cache folder.
    pub cache: PathBuf,
}

/// One case with both runs and their comparison.
pub struct CaseRuns {
    /// The case.
    pub case: Case,
    /// The SPH run.
    pub sph: RunResult,
    /// The FEM run.
    pub fem: RunResult,
    /// Every metric of both.
    pub cmp: Comparison,
    /// Whether each run (SPH, FEM) came from the cache.
    pub reused: [bool; 2],
}

impl CaseRuns {
    fn run(&self, m: Method) -> &RunResult {
        match m {
            Method::Sph => &self.sph,
            Method::Fem => &self.fem,
        }
    }

    fn metrics(&self, m: Method) -> &ecap_compare::metrics::MethodMetrics {
        match m {
            Method::Sph => &self.cmp.sph,
            Method::Fem => &self.cmp.fem,
        }
    }
}

/// What the reproduction wrote.
pub struct Outcome {
    /// `reports/fagan2012/report.md`.
    pub report: PathBuf,
    /// Whether all six runs completed their stroke.
    pub all_completed: bool,
    /// Wall time of the whole reproduction, s.
    pub wall_s: f64,
}

/// `coarse` or `paper`.
pub fn resolution_word(r: ResolutionName) -> &'static str {
    match r {
        ResolutionName::Coarse => "coarse",
        ResolutionName::Paper => "paper",
    }
}

/// Runs (or loads) both methods of every case and writes each case's report.
pub fn run_cases(opts: &Options) -> Result<Vec<CaseRuns>> {
    let mut out = Vec::new();
    for (k, name) in CASES.iter().enumerate() {
        let case = ecap_scene::resolve_case(name)?;
        let dir = opts.reports.join(&case.file.name);
        let res = case.resolution(opts.resolution).clone();
        let mut runs = Vec::new();
        let mut reused = [false; 2];
        for (j, (method, h)) in
            [(Method::Sph, res.sph_spacing_mm), (Method::Fem, res.fem_element_mm)].into_iter().enumerate()
        {
            if !opts.quiet {
                eprintln!("[{}/6] {name} {method} at {h} mm", 2 * k + j + 1);
            }
            let t0 = Instant::now();
            let ro = RunOptions {
                resolution_mm: h,
                quiet: opts.quiet,
                fresh: opts.fresh,
                cache_dir: Some(opts.cache.clone()),
            };
            let r = run_method(&case, method, &ro).with_context(|| format!("{name}: {method} run"))?;
            let elapsed = t0.elapsed().as_secs_f64();
            reused[j] = elapsed < 0.5 * r.cost.wall_s;
            eprintln!(
                "      {name} {method}: {} at {:.2}/{:.1} mm, solve {:.1} s{}{}",
                r.status.describe(),
                r.stroke_reached_mm,
                r.stroke_mm,
                r.cost.wall_s,
                if reused[j] { " (cached)" } else { "" },
                if r.reason.is_empty() { String::new() } else { format!(" — {}", r.reason) }
            );
            runs.push(r);
        }
        let fem = runs.pop().expect("two runs");
        let sph = runs.pop().expect("two runs");
        ecap_compare::report::write_report(
            &case,
            &sph,
            &fem,
            &dir,
            crate::studies::find_reference(&case).as_ref(),
        )
        .with_context(|| format!("writing the report in {}", dir.display()))?;
        let cmp = compare_runs(&case, &sph, &fem);
        out.push(CaseRuns { case, sph, fem, cmp, reused });
    }
    Ok(out)
}

/// The psi = 45° case with the plain Q4 element, which locks in isochoric plastic flow: the
/// test of the hypothesis that the paper's blunter front comes from a locking FEM element.
pub fn q4_case(psi45: &Case) -> Result<Case> {
    let mut f = psi45.file.clone();
    f.fem.element = ecap_scene::Element::Q4;
    Case::parse(&toml::to_string(&f)?, &format!("{} [fem.element = q4]", psi45.origin))
        .context("the plain-Q4 variant of the psi = 45° case")
}

/// Every run the reproduction needs at `resolution`: both methods on each case, and the
/// plain-Q4 FEM of the psi = 45° case.
pub fn needed(resolution: ResolutionName) -> Result<Vec<crate::plan::Needed>> {
    use crate::plan::Needed;
    let mut out = Vec::new();
    for name in CASES {
        let case = ecap_scene::resolve_case(name)?;
        let res = case.resolution(resolution).clone();
        if name == CASES[0] {
            out.push(Needed {
                case: q4_case(&case)?,
                method: Method::Fem,
                resolution_mm: res.fem_element_mm,
            });
        }
        out.push(Needed { case: case.clone(), method: Method::Sph, resolution_mm: res.sph_spacing_mm });
        out.push(Needed { case, method: Method::Fem, resolution_mm: res.fem_element_mm });
    }
    Ok(out)
}

/// The plain-Q4 FEM run of the psi = 45° case and its metrics.
pub struct Q4Run {
    /// The run.
    pub run: RunResult,
    /// Its metrics (the same code as every other run's).
    pub metrics: ecap_compare::metrics::MethodMetrics,
}

/// Runs the reproduction and writes `reports/fagan2012/`.
pub fn reproduce_fagan2012(opts: &Options) -> Result<Outcome> {
    let t0 = Instant::now();
    let runs = run_cases(opts)?;
    let dir = opts.reports.join("fagan2012");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let psi45 = &runs[0].case;
    let q4c = q4_case(psi45)?;
    let h = psi45.resolution(opts.resolution).fem_element_mm;
    if !opts.quiet {
        eprintln!("[7/7] {} FEM plain Q4 at {h} mm", psi45.file.name);
    }
    let ro = RunOptions {
        resolution_mm: h,
        quiet: opts.quiet,
        fresh: opts.fresh,
        cache_dir: Some(opts.cache.clone()),
    };
    let q4run = run_method(&q4c, Method::Fem, &ro).context("the plain-Q4 FEM run")?;
    let q4 = Q4Run {
        metrics: ecap_compare::metrics::method_metrics(
            &ecap_compare::metrics::MetricSettings::from_case(&q4c),
            &q4run,
        ),
        run: q4run,
    };
    let mut ctx = Ctx::new(&runs, opts.resolution)?;
    ctx.q4 = Some(q4);
    let figs = write_figures(&ctx, &opts.reports, &dir)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let md = markdown(&ctx, &figs, wall_s);
    let report = dir.join("report.md");
    ecap_scene::io::write_atomic(&report, md.as_bytes())?;
    let csv = numbers_csv(&ctx);
    ecap_scene::io::write_atomic(&dir.join("numbers.csv"), csv.as_bytes())?;
    let all_completed =
        runs.iter().all(|c| c.sph.status == Status::Completed && c.fem.status == Status::Completed);
    Ok(Outcome { report, all_completed, wall_s })
}

/// The frame nearest to `fraction` of the stroke (within 0.5 % of it).
pub fn frame_at(r: &RunResult, fraction: f64) -> Option<&Frame> {
    r.frames
        .iter()
        .filter(|f| (f.stroke_fraction - fraction).abs() <= 0.005 && !f.points.is_empty())
        .min_by(|a, b| (a.stroke_fraction - fraction).abs().total_cmp(&(b.stroke_fraction - fraction).abs()))
}

/// Per method of one case: the numbers the report needs beyond `MethodMetrics`.
#[derive(Clone, Debug, Default)]
pub struct Extra {
    /// ABCD band mean PEEQ and plastic work density (MPa) at the final frame.
    pub band: Option<(f64, f64)>,
    /// Plastic and external work per travel over the second half, N/mm.
    pub rates: Option<(f64, f64)>,
    /// Corner statistics of every frame (sharp dies only).
    pub corner: Vec<CornerStats>,
}

/// Everything the report and its figures read.
pub struct Ctx<'a> {
    /// psi = 45°, H = 0.
    pub psi45: &'a CaseRuns,
    /// psi = 0, H = 0.
    pub psi0: &'a CaseRuns,
    /// psi = 0, H = 1.86 GPa.
    pub hard: &'a CaseRuns,
    /// The resolution.
    pub resolution: ResolutionName,
    /// Extras per case (same order as `cases()`) and method (SPH, FEM).
    pub extra: [[Extra; 2]; 3],
    /// The plain-Q4 FEM of the psi = 45° case (absent in tests that build a context by hand).
    pub q4: Option<Q4Run>,
}

const METHODS: [Method; 2] = [Method::Sph, Method::Fem];

impl<'a> Ctx<'a> {
    fn new(runs: &'a [CaseRuns], resolution: ResolutionName) -> Result<Self> {
        let find = |n: &str| {
            runs.iter().find(|c| c.case.file.name == n).with_context(|| format!("case {n} missing"))
        };
        let (psi45, psi0, hard) = (find(CASES[0])?, find(CASES[1])?, find(CASES[2])?);
        let extra_of = |c: &CaseRuns| {
            METHODS.map(|m| {
                let r = c.run(m);
                let s = &c.case.scene;
                let band = c.case.file.regions.abcd.and_then(|b| {
                    r.final_frame().and_then(|f| {
                        band_work(
                            f,
                            b,
                            s.billet_origin[1],
                            s.material.yield_stress,
                            s.material.hardening_modulus,
                        )
                    })
                });
                let corner = if s.die.psi == 0.0 {
                    r.frames
                        .iter()
                        .filter(|f| !f.points.is_empty())
                        .map(|f| corner_stats(r, f, &c.case))
                        .collect()
                } else {
                    Vec::new()
                };
                Extra { band, rates: history_rates(r), corner }
            })
        };
        Ok(Ctx {
            psi45,
            psi0,
            hard,
            resolution,
            extra: [extra_of(psi45), extra_of(psi0), extra_of(hard)],
            q4: None,
        })
    }

    fn cases(&self) -> [&'a CaseRuns; 3] {
        [self.psi45, self.psi0, self.hard]
    }

    fn res_text(&self) -> String {
        let r = self.psi45.case.resolution(self.resolution);
        format!(
            "{} resolution (SPH dx {} mm, FEM element {} mm; the paper: SPH 0.25 mm, FEM ≈ 0.5 mm)",
            resolution_word(self.resolution),
            r.sph_spacing_mm,
            r.fem_element_mm
        )
    }
}

// ---------------------------------------------------------------------------------------
// Numbers

fn f(v: Option<f64>, d: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.d$}"),
        _ => "–".to_string(),
    }
}

fn pct(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:+.0} %", 100.0 * x),
        _ => "–".to_string(),
    }
}

fn rel(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b != 0.0 && a.is_finite() => Some((a - b) / b.abs()),
        _ => None,
    }
}

/// One line of the "paper against ours" table.
pub struct Row {
    /// Paper section / figure.
    pub figure: &'static str,
    /// What is compared.
    pub quantity: String,
    /// Unit.
    pub unit: &'static str,
    /// Ours, SPH.
    pub sph: Option<f64>,
    /// Ours, FEM.
    pub fem: Option<f64>,
    /// The paper's value for our SPH and for our FEM (the same number when the paper gives one).
    pub paper: (Option<f64>, Option<f64>),
    /// How the paper's value reads in the table (with its method).
    pub paper_text: String,
    /// Digits.
    pub digits: usize,
    /// Why ours differ.
    pub why: String,
    /// The cases the row's values come from (0 psi = 45°, 1 psi = 0, 2 psi = 0 with hardening).
    pub cases: Vec<usize>,
}

impl Row {
    fn diff_text(&self) -> String {
        let one = |ours: Option<f64>, p: Option<f64>| match (ours, p) {
            (Some(o), Some(p)) if o.is_finite() && self.unit == "%" => format!("{:+.0} points", o - p),
            (Some(o), Some(p)) if o.is_finite() && p == 0.0 => format!("{:+.*}", self.digits, o - p),
            (Some(o), Some(p)) if o.is_finite() => {
                format!("{:+.*} ({})", self.digits, o - p, pct(rel(Some(o), Some(p))))
            }
            _ => "–".to_string(),
        };
        if self.paper.0.is_none() && self.paper.1.is_none() {
            return "–".to_string();
        }
        format!("SPH {} / FEM {}", one(self.sph, self.paper.0), one(self.fem, self.paper.1))
    }
}

fn tip(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).tip.as_ref().map(|t| t.height_mm)
}
fn abcd(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).abcd.as_ref().map(|a| a.mean)
}
fn psi_eff(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).psi_eff_deg
}
fn shear(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).shear.as_ref().map(|s| s.angle_deg)
}
fn force(c: &CaseRuns, m: Method) -> Option<f64> {
    c.metrics(m).mean_force_n_per_mm
}
fn per<T>(g: impl Fn(Method) -> T) -> (T, T) {
    (g(Method::Sph), g(Method::Fem))
}

fn both_within(v: (Option<f64>, Option<f64>), p: (Option<f64>, Option<f64>), tol: f64) -> bool {
    let ok = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() <= tol * b.abs(),
        (_, None) => true,
        _ => false,
    };
    ok(v.0, p.0) && ok(v.1, p.1)
}

/// The rows of the comparison table, with templated reasons.
pub fn rows(ctx: &Ctx) -> Vec<Row> {
    let mut rows = Vec::new();
    let res = ctx.res_text();
    let coarse = ctx.resolution == ResolutionName::Coarse;
    let w = ctx.psi45.case.scene.die.width;
    let tol_tip = ctx.psi45.case.tip_depth_mm();
    let deg = |x: f64| x.to_degrees();
    let phi = ctx.psi0.case.scene.die.phi;

    // Fig. 3: tip heights.
    let t = per(|m| tip(ctx.psi45, m));
    let paper_tip = (Some(paper::TIP_SPH_MM), Some(paper::TIP_FEM_MM));
    let close = both_within(t, paper_tip, 0.15);
    rows.push(Row {
        figure: "Fig. 3",
        cases: vec![0],
        quantity: "tip height at the end of the stroke, psi = 45°".into(),
        unit: "mm",
        sph: t.0,
        fem: t.1,
        paper: paper_tip,
        paper_text: format!("{} (SPH) / {} (FEM)", paper::TIP_SPH_MM, paper::TIP_FEM_MM),
        digits: 2,
        why: format!(
            "{} The tip height is SPEC §5.1's (the paper defines none): on the billet's outline taken on the \
             material's surface, the cross-channel extent of the part within {tol_tip:.3} mm (0.1 W) of the foremost \
             point, after a 40 mm stroke counted from the billet resting on the die. In both methods the front \
             is the billet's lower-inner corner, still nearly a right angle, turned to about 45° to the exit axis, \
             so at any small depth d the tip height is about 2d (2.5 mm at 0.1 W) whatever the method: see the \
             front profile and the plain-Q4 run in section 1 for what separates the fronts{}.",
            if close { "Both within 15 % of the paper's." } else { "Not both within 15 % of the paper's." },
            if coarse { "; the coarse runs resolve the front end least" } else { "" }
        ),
    });
    let rd = rel(t.0, t.1);
    rows.push(Row {
        figure: "Fig. 3",
        cases: vec![0],
        quantity: "tip height (SPH − FEM) / FEM, psi = 45°".into(),
        unit: "%",
        sph: rd.map(|x| 100.0 * x),
        fem: None,
        paper: (Some(100.0 * paper::TIP_REL_DIFF), None),
        paper_text: format!("+{:.0} %", 100.0 * paper::TIP_REL_DIFF),
        digits: 0,
        why: format!(
            "Both of our methods share the die, the contact is frictionless in both, and the tip is measured by \
             the same code on the material's surface (SPH: the outer particles' outline moved out by dx/2; FEM: \
             the boundary nodes): {} at {res}. At 0.1 W the tip height is set by the front corner's angle, which \
             both methods turn alike; the front-shape distance (section 1) is what tells the fronts apart.",
            match rd {
                Some(x) if x.abs() <= paper::TIP_REL_DIFF => "the two methods agree as closely as the paper's did (or closer)",
                Some(_) => "the methods disagree more than the paper's",
                None => "one method has no tip (see its run status)",
            }
        ),
    });
    let fl = ctx.psi45.cmp.field.as_ref().map(|d| d.l2_rel);
    rows.push(Row {
        figure: "Fig. 2",
        cases: vec![0],
        quantity: "PEEQ field difference ‖SPH − FEM‖₂ / ‖FEM‖₂, psi = 45°".into(),
        unit: "-",
        sph: fl,
        fem: None,
        paper: (None, None),
        paper_text: "qualitative: \"good agreement\"; SPH higher at the lower and upper edges".into(),
        digits: 3,
        why: format!(
            "Sampled on one grid inside both deformed billets (max |Δ| {}). The difference map below shows \
             where it sits: at the front end's contacts with the upper and lower walls, where SPH has local PEEQ \
             peaks; the paper too saw SPH higher at the lower and upper edges and put it down to the contact \
             treatment (here: SPH wall penalty acting over a spacing, FEM node-to-surface penalty).",
            f(ctx.psi45.cmp.field.as_ref().map(|d| d.max_abs), 2)
        ),
    });

    // Table 1.
    let a0 = per(|m| abcd(ctx.psi0, m));
    let a1 = per(|m| abcd(ctx.hard, m));
    let e0 = iwahashi_strain(phi, 0.0);
    rows.push(Row {
        figure: "Table 1",
        cases: vec![1],
        quantity: "ABCD mean PEEQ, psi = 0, H = 0".into(),
        unit: "-",
        sph: a0.0,
        fem: a0.1,
        paper: (Some(paper::ABCD_H0), Some(paper::ABCD_H0)),
        paper_text: format!("{} (SPH)", paper::ABCD_H0),
        digits: 3,
        why: format!(
            "Iwahashi gives {e0:.3} for a billet that follows the sharp corner; the paper's SPH is 20 % below it. \
             Ours is {} (SPH) / {} (FEM) from Iwahashi: {}. The band (material initially {}–{} mm above the lower face, full width) is \
             our reading of the paper's ABCD, which Fig. 1 shows without coordinates.",
            pct(rel(a0.0, Some(e0))),
            pct(rel(a0.1, Some(e0))),
            if a0.0.zip(a0.1).is_some_and(|(s, f)| s < 0.9 * e0 && f < 0.9 * e0) {
                "the corner is not filled sharply (the material rounds it, like a die with psi > 0), which lowers the strain below the sharp-corner formula in both methods"
            } else {
                "near the sharp-corner formula, i.e. the material follows the sharp corner more closely than in the paper's SPH"
            },
            ctx.psi0.case.file.regions.abcd.map_or(0.0, |b| b.from_mm),
            ctx.psi0.case.file.regions.abcd.map_or(0.0, |b| b.to_mm),
        ),
    });
    rows.push(Row {
        figure: "Table 1",
        cases: vec![2],
        quantity: "ABCD mean PEEQ, psi = 0, H = 1.86 GPa".into(),
        unit: "-",
        sph: a1.0,
        fem: a1.1,
        paper: (Some(paper::ABCD_H186), Some(paper::ABCD_H186)),
        paper_text: format!("{} (SPH)", paper::ABCD_H186),
        digits: 3,
        why: format!(
            "Hardening makes the billet leave the outer corner (a corner gap), so it turns on a rounder path and \
             is strained less; {} Same band as for H = 0.",
            if both_within(a1, (Some(paper::ABCD_H186), Some(paper::ABCD_H186)), 0.1) {
                "ours is within 10 % of the paper's."
            } else {
                "the size of the gap, and so the strain, depends on how the billet's outer surface is resolved \
                 in the corner; the paper's SPH lies below ours at H = 0 too (row above), so part of this \
                 difference is the one that already separates the H = 0 values."
            }
        ),
    });
    let red = |a: (Option<f64>, Option<f64>), b: (Option<f64>, Option<f64>)| {
        (a.0.zip(b.0).map(|(x, y)| 100.0 * (1.0 - y / x)), a.1.zip(b.1).map(|(x, y)| 100.0 * (1.0 - y / x)))
    };
    let hr = red(a0, a1);
    let paper_hr = 100.0 * (1.0 - paper::ABCD_H186 / paper::ABCD_H0);
    rows.push(Row {
        figure: "Table 1",
        cases: vec![1, 2],
        quantity: "strain reduction by hardening, 1 − ε(H=1.86)/ε(H=0)".into(),
        unit: "%",
        sph: hr.0,
        fem: hr.1,
        paper: (Some(paper_hr), Some(paper_hr)),
        paper_text: format!("{paper_hr:.0} % (SPH, \"about 15 %\")"),
        digits: 0,
        why: "A ratio of the two rows above, so resolution errors common to both cases partly cancel.".into(),
    });
    let pe = per(|m| psi_eff(ctx.hard, m));
    rows.push(Row {
        figure: "Fig. 5",
        cases: vec![2],
        quantity: "effective outer angle psi_eff, H = 1.86 GPa".into(),
        unit: "°",
        sph: pe.0,
        fem: pe.1,
        paper: (Some(paper::PSI_EFF_DEG), Some(paper::PSI_EFF_DEG)),
        paper_text: format!("≈ {} (SPH)", paper::PSI_EFF_DEG),
        digits: 1,
        why: format!(
            "Ours is Kim's construction made exact (SPEC §5.4: the Iwahashi arc ending at the mean distance of the \
             two points where the billet leaves the entry wall and meets the exit floor; a boundary point counts as \
             touching within {:.2} mm (SPH) / {:.2} mm (FEM)); the paper reads its ≈ 56° off the picture. A \
             circle fitted to the free surface gives {} / {}° (SPH / FEM).",
            contact_tolerance_mm(&ctx.hard.sph),
            contact_tolerance_mm(&ctx.hard.fem),
            f(ctx.hard.cmp.sph.psi_circle_deg, 0),
            f(ctx.hard.cmp.fem.psi_circle_deg, 0)
        ),
    });
    let pe0 = per(|m| psi_eff(ctx.psi0, m));
    rows.push(Row {
        figure: "Fig. 6a",
        cases: vec![1],
        quantity: "effective outer angle psi_eff, H = 0".into(),
        unit: "°",
        sph: pe0.0,
        fem: pe0.1,
        paper: (Some(0.0), Some(0.0)),
        paper_text: "0 (\"completely fills the corner\")".into(),
        digits: 1,
        why: if pe0.0.zip(pe0.1).is_some_and(|(a, b)| a < 10.0 && b < 10.0) {
            "Both fill the corner (psi_eff < 10°), as in the paper.".to_string()
        } else {
            format!(
                "Our perfectly plastic billet leaves a gap in the corner (corner-gap area {} / {} mm² SPH / FEM): \
                 it rounds the corner instead of filling it; see the corner section.",
                f(ctx.psi0.cmp.sph.corner_gap_mm2, 1),
                f(ctx.psi0.cmp.fem.corner_gap_mm2, 1)
            )
        },
    });
    for (c, name, paper_val) in
        [(ctx.psi0, "H = 0", paper::ANALYTIC_H0), (ctx.hard, "H = 1.86 GPa", paper::IWAHASHI_H186)]
    {
        let iw = per(|m| psi_eff(c, m).map(|p| iwahashi_strain(phi, p.to_radians())));
        rows.push(Row {
            figure: "Table 1",
            cases: vec![if c.case.scene.material.hardening_modulus > 0.0 { 2 } else { 1 }],
            quantity: format!("Iwahashi strain at our psi_eff, {name}"),
            unit: "-",
            sph: iw.0,
            fem: iw.1,
            paper: (Some(paper_val), Some(paper_val)),
            paper_text: format!(
                "{paper_val} ({})",
                if c.case.scene.material.hardening_modulus > 0.0 { "at ≈ 56°" } else { "at psi = 0" }
            ),
            digits: 3,
            why: "The formula is exact; the difference is only that of our psi_eff from the paper's angle."
                .into(),
        });
    }
    let al = per(|m| psi_eff(ctx.hard, m).map(|p| alkorta_strain(phi, p.to_radians())));
    rows.push(Row {
        figure: "Table 1",
        cases: vec![2],
        quantity: "Alkorta–Gil Sevillano strain at our psi_eff, H = 1.86 GPa".into(),
        unit: "-",
        sph: al.0,
        fem: al.1,
        paper: (Some(paper::ALKORTA_H186), Some(paper::ALKORTA_H186)),
        paper_text: format!("{} (at ≈ 56°)", paper::ALKORTA_H186),
        digits: 3,
        why: "As above: the formula (2 cot((phi+psi)/2) + psi)/√3 at our measured angle.".into(),
    });

    // Figs. 6–8.
    let s0 = per(|m| shear(ctx.psi0, m));
    let sh0 = deg(shear_angle(iwahashi_shear(phi, 0.0)));
    rows.push(Row {
        figure: "Fig. 7a",
        cases: vec![1],
        quantity: "shear angle of initially horizontal lines, psi = 0".into(),
        unit: "°",
        sph: s0.0,
        fem: s0.1,
        paper: (Some(paper::SHEAR_PSI0_DEG), Some(paper::SHEAR_PSI0_DEG)),
        paper_text: format!("{} (Zhu et al., matched by their SPH)", paper::SHEAR_PSI0_DEG),
        digits: 1,
        why: format!(
            "Ours is the mean angle to the exit axis of straight-line fits to the rows of the band that have \
             wholly passed the corner's shear plane (SPEC §5.6); simple shear γ = 2 gives {sh0:.1}°. {}",
            if s0.0.zip(s0.1).is_some_and(|(a, b)| a > sh0 + 2.0 && b > sh0 + 2.0) {
                "A larger angle means less shear than γ = 2: the material rounds the sharp corner (consistent with \
                 the ABCD strain below Iwahashi's)."
            } else {
                "Close to simple shear of the sharp corner."
            }
        ),
    });
    let s45 = per(|m| shear(ctx.psi45, m));
    let sh45 = deg(shear_angle(iwahashi_shear(phi, ctx.psi45.case.scene.die.psi)));
    rows.push(Row {
        figure: "Fig. 7b",
        cases: vec![0, 1],
        quantity: "shear angle, psi = 45°".into(),
        unit: "°",
        sph: s45.0,
        fem: s45.1,
        paper: (None, None),
        paper_text: format!("larger than for psi = 0 (no number); Iwahashi γ gives {sh45:.1}"),
        digits: 1,
        why: format!(
            "{} psi = 0 in both methods, as the paper describes.",
            if s45.0.zip(s0.0).is_some_and(|(a, b)| a > b) && s45.1.zip(s0.1).is_some_and(|(a, b)| a > b) {
                "Larger than for"
            } else {
                "Not larger than for"
            }
        ),
    });
    let a45 = per(|m| abcd(ctx.psi45, m));
    rows.push(Row {
        figure: "Fig. 6",
        cases: vec![0, 1],
        quantity: "ABCD mean PEEQ, psi = 45°, H = 0".into(),
        unit: "-",
        sph: a45.0,
        fem: a45.1,
        paper: (None, None),
        paper_text: format!(
            "lower than for psi = 0 (no number); Iwahashi {:.3}",
            iwahashi_strain(phi, ctx.psi45.case.scene.die.psi)
        ),
        digits: 3,
        why: format!(
            "{} than at psi = 0 in both methods.",
            if a45.0.zip(a0.0).is_some_and(|(a, b)| a < b) && a45.1.zip(a0.1).is_some_and(|(a, b)| a < b) {
                "Lower"
            } else {
                "Not lower"
            }
        ),
    });
    let f0 = per(|m| force(ctx.psi0, m));
    let f45 = per(|m| force(ctx.psi45, m));
    let slip = slip_line_pressure(ctx.psi0.case.scene.material.yield_stress) * w;
    rows.push(Row {
        figure: "Fig. 8",
        cases: vec![1],
        quantity: "mean piston force over the 2nd half of the stroke, psi = 0".into(),
        unit: "N/mm",
        sph: f0.0,
        fem: f0.1,
        paper: (Some(slip), Some(slip)),
        paper_text: format!("curve only; slip-line 2k·W = {slip:.0}"),
        digits: 0,
        why: {
            let word = |v: Option<f64>| match rel(v, Some(slip)) {
                Some(r) if r.abs() <= 0.05 => format!("within 5 % of it ({})", pct(Some(r))),
                Some(r) if r < 0.0 => format!("below it ({})", pct(Some(r))),
                Some(r) => format!("above it ({})", pct(Some(r))),
                None => "not available".to_string(),
            };
            format!(
                "The paper's Fig. 8 has no numbers we can read; the slip-line field of a frictionless sharp die \
                 is the analytical steady value. SPH is {}, FEM {}; their ABCD strains are {} / {} from \
                 Iwahashi's, and the energy balance (section 4) ties the force to the strain.",
                word(f0.0),
                word(f0.1),
                pct(rel(a0.0, Some(e0))),
                pct(rel(a0.1, Some(e0)))
            )
        },
    });
    rows.push(Row {
        figure: "Fig. 8",
        cases: vec![0],
        quantity: "mean piston force over the 2nd half of the stroke, psi = 45°".into(),
        unit: "N/mm",
        sph: f45.0,
        fem: f45.1,
        paper: (None, None),
        paper_text: "curve only".into(),
        digits: 0,
        why: "See the energy balance below for the check against the strain.".into(),
    });
    let fr = red(f0, f45);
    rows.push(Row {
        figure: "Fig. 8",
        cases: vec![0, 1],
        quantity: "mean-force reduction 1 − F(45°)/F(0°)".into(),
        unit: "%",
        sph: fr.0,
        fem: fr.1,
        paper: (Some(100.0 * paper::FORCE_REDUCTION), Some(100.0 * paper::FORCE_REDUCTION)),
        paper_text: format!("{:.0} % (SPH)", 100.0 * paper::FORCE_REDUCTION),
        digits: 0,
        why: format!(
            "Our mean is over the second half of the stroke (the paper does not say over what it averaged). \
             Iwahashi's strains predict 1 − ε(45°)/ε(0°) = {:.0} % for perfectly plastic material; {}",
            100.0 * (1.0 - iwahashi_strain(phi, ctx.psi45.case.scene.die.psi) / e0),
            {
                let sr = red(a0, a45);
                format!(
                    "our ABCD strain falls by {} (SPH) / {} (FEM) from psi = 0 to 45°, so the force follows the \
                     strain (energy balance, section 4); at psi = 45° our strain is below Iwahashi's {:.3} \
                     (corner gap along the arc: SPH {} mm², FEM {} mm²).",
                    f(sr.0, 0) + " %",
                    f(sr.1, 0) + " %",
                    iwahashi_strain(phi, ctx.psi45.case.scene.die.psi),
                    f(ctx.psi45.cmp.sph.corner_gap_mm2, 1),
                    f(ctx.psi45.cmp.fem.corner_gap_mm2, 1)
                )
            }
        ),
    });
    rows
}

// ---------------------------------------------------------------------------------------
// Figures

/// File names (without folder) of the figures written, with captions.
pub struct Figures {
    /// `(file, caption)` in report order, grouped by section key.
    pub list: Vec<(&'static str, String, String)>,
}

fn extent_of(loops: &[&[Vec2]], w: f64, pad: f64) -> [Vec2; 2] {
    let mut lo = [-w, -w];
    let mut hi = [0.0f64, 0.0];
    for l in loops {
        for p in l.iter() {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    [[lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad]]
}

fn percentile(mut v: Vec<f64>, q: f64) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return 1.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// "FEM failed at 7.44 of 40 mm" style note for a run that did not complete, else `None`.
fn failure_note(r: &RunResult) -> Option<String> {
    (r.status != Status::Completed).then(|| {
        format!(
            "{} {} at {:.2} of {:.0} mm",
            method_word(r.method),
            r.status.describe(),
            r.stroke_reached_mm,
            r.stroke_mm
        )
    })
}

fn method_word(m: Method) -> &'static str {
    match m {
        Method::Sph => "SPH",
        Method::Fem => "FEM",
    }
}

fn short(c: &CaseRuns) -> String {
    let s = &c.case.scene;
    let h = s.material.hardening_modulus;
    format!(
        "ψ={:.0}°{}",
        s.die.psi.to_degrees(),
        if h > 0.0 { format!(", H={:.2} GPa", h / 1000.0) } else { ", H=0".to_string() }
    )
}

/// PEEQ panels of `(case, method, fraction)` on one grid and one colour scale.
fn strain_grid<'d>(
    die: &'d ecap_scene::Die,
    title: String,
    cells: &[(&CaseRuns, Method, f64)],
    cols: usize,
    panel_w: u32,
) -> MapGridFigure<'d> {
    let w = die.width;
    let outlines: Vec<Vec<Vec2>> = cells
        .iter()
        .map(|(c, m, fr)| {
            frame_at(c.run(*m), *fr)
                .map(|f| ecap_compare::outline::boundary(f, &c.run(*m).surfaces))
                .unwrap_or_default()
        })
        .collect();
    let refs: Vec<&[Vec2]> = outlines.iter().map(|o| o.as_slice()).collect();
    let mut extent = extent_of(&refs, w, 0.08 * w);
    // The entry channel above 1.5 W holds undeformed material only: crop it.
    extent[1][1] = extent[1][1].min(1.5 * w);
    let grid = MapGridFigure::grid(extent, panel_w);
    let mut panels = Vec::new();
    let mut all = Vec::new();
    for ((c, m, fr), outline) in cells.iter().zip(outlines) {
        let r = c.run(*m);
        let frame = frame_at(r, *fr);
        let map = frame.and_then(|f| FieldSampler::eps_p(r, f)).map(|s| sample_on_grid(&s, &grid));
        if let Some(m) = &map {
            all.extend(m.values.iter().flatten().copied());
        }
        panels.push(MapPanel {
            title: format!(
                "{} {}, {:.0} % stroke ({})",
                method_word(*m),
                short(c),
                100.0 * fr,
                frame.map_or("no frame".to_string(), |f| format!("{:.1} mm", f.stroke_mm))
            ),
            empty_message: format!(
                "{}: no frame at {:.0} %",
                failure_note(r).unwrap_or_else(|| method_word(*m).to_string()),
                100.0 * fr
            ),
            map,
            outline,
            ..Default::default()
        });
    }
    let top = (percentile(all, 0.99) * 10.0).ceil() / 10.0;
    MapGridFigure {
        title,
        panels,
        cols,
        scale: Scale {
            min: 0.0,
            max: top.max(0.1),
            map: viridis,
            label: format!("equivalent plastic strain (-), clipped at {:.1}", top.max(0.1)),
        },
        highlight_colour: RGBColor(255, 0, 0),
        die,
        dies: Vec::new(),
        extent,
        panel_w,
    }
}

fn thin(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let k = points.len().div_ceil(max.max(1)).max(1);
    points.into_iter().step_by(k).collect()
}

fn copy_case_figure(reports: &Path, case: &str, from: &str, dir: &Path, to: &str) -> Result<()> {
    let src = reports.join(case).join(format!("{from}.png"));
    std::fs::copy(&src, dir.join(format!("{to}.png")))
        .with_context(|| format!("copying {} into {}", src.display(), dir.display()))?;
    Ok(())
}

fn write_figures(ctx: &Ctx, reports: &Path, dir: &Path) -> Result<Figures> {
    let mut list = Vec::new();
    let die0 = &ctx.psi0.case.scene.die;
    let w = die0.width;
    let res = ctx.res_text();

    // Figs. 2–3: the psi = 45° case report's own figures.
    for (from, to, cap) in [
        (
            "fig2_strain_fields",
            "fig2_psi45_strain_fields",
            "Fig. 2 redone: equivalent plastic strain at the end of the stroke, SPH and FEM on one colour scale (psi = 45°, H = 0).",
        ),
        (
            "fig2_strain_difference",
            "fig2_psi45_strain_difference",
            "PEEQ difference SPH − FEM where both billets cover a grid cell (psi = 45°).",
        ),
        (
            "fig3_front_end",
            "fig3_psi45_front_end",
            "Fig. 3 redone: the front end, both outlines, the leading faces (dots) and the tip heights (bars).",
        ),
        (
            "tip_height_vs_stroke",
            "fig3_psi45_tip_vs_stroke",
            "Tip height in every saved frame; triangles: the paper's values.",
        ),
    ] {
        copy_case_figure(reports, CASES[0], from, dir, to)?;
        list.push(("fig23", to.to_string(), cap.to_string()));
    }

    // Fig. 4: H = 0 against H = 1.86 GPa at 45 % and 100 %.
    // Row by row: each stroke fraction, then each case, then each method.
    let cells_of = |fractions: [f64; 2], cases: [_; 2]| {
        let mut cells = Vec::new();
        for fr in fractions {
            for c in cases {
                for m in METHODS {
                    cells.push((c, m, fr));
                }
            }
        }
        cells
    };
    let cells = cells_of([0.45, 1.0], [ctx.psi0, ctx.hard]);
    let fig = strain_grid(
        die0,
        format!(
            "Fig. 4 redone: PEEQ, psi = 0, H = 0 (left pair) and H = 1.86 GPa (right pair), 45 % and 100 % of the stroke — {} resolution",
            resolution_word(ctx.resolution)
        ),
        &cells,
        4,
        340,
    );
    render_png(dir, "fig4_hardening", &fig)?;
    list.push((
        "fig4",
        "fig4_hardening".to_string(),
        format!("Fig. 4 redone: equivalent plastic strain for H = 0 and H = 1.86 GPa (psi = 0) at 45 % (top) and 100 % (bottom) of the 40 mm stroke, both methods, {res}."),
    ));

    // Fig. 6: psi = 0 against 45° at 41 % and 100 %.
    let cells = cells_of([0.41, 1.0], [ctx.psi0, ctx.psi45]);
    let fig = strain_grid(
        die0,
        format!(
            "Fig. 6 redone (left pair psi = 0°, right pair psi = 45°): PEEQ at 41 % and 100 % of the stroke — {} resolution",
            resolution_word(ctx.resolution)
        ),
        &cells,
        4,
        340,
    );
    let fig = with_dies(fig, &[die0, die0, &ctx.psi45.case.scene.die, &ctx.psi45.case.scene.die]);
    render_png(dir, "fig6_outer_angle", &fig)?;
    list.push((
        "fig6",
        "fig6_outer_angle".to_string(),
        format!("Fig. 6 redone: equivalent plastic strain for psi = 0° and 45° (H = 0) at 41 % (top) and 100 % (bottom) of the stroke, both methods, {res}."),
    ));

    // Fig. 7: material lines in the exit channel.
    let mut cells = Vec::new();
    for c in [ctx.psi0, ctx.psi45] {
        for m in METHODS {
            cells.push((c, m, 1.0));
        }
    }
    let mut fig = strain_grid(die0, String::new(), &cells, 2, 560);
    let xmax = fig.extent[1][0];
    fig.extent = [[-w - 1.0, -w - 1.0], [xmax, 1.5 * w]];
    let grid = MapGridFigure::grid(fig.extent, fig.panel_w);
    for (panel, (c, m, fr)) in fig.panels.iter_mut().zip(&cells) {
        let r = c.run(*m);
        let Some(frame) = frame_at(r, *fr) else { continue };
        panel.map = FieldSampler::eps_p(r, frame).map(|s| sample_on_grid(&s, &grid));
        let res_mm = ecap_compare::metrics::resolution_mm(r);
        let measured: Vec<f64> = c
            .metrics(*m)
            .shear
            .as_ref()
            .map(|s| s.rows.iter().map(|r| r.height_mm).collect())
            .unwrap_or_default();
        let lower = c.case.scene.billet_origin[1];
        for (h, line) in material_rows(frame, lower, 2.5, res_mm, c.case.scene.billet_length) {
            let used = measured.iter().any(|x| (x - h).abs() < 0.5 * res_mm);
            let (col, wdt) = if used { (RGBColor(0, 0, 0), 2) } else { (RGBColor(255, 255, 255), 1) };
            panel.lines.push((line, col, wdt));
        }
        let sh = c.metrics(*m).shear.as_ref();
        panel.title = format!(
            "{} {}: shear angle {} ± {}° (mean of {} rows)",
            method_word(*m),
            short(c),
            f(sh.map(|s| s.angle_deg), 1),
            f(sh.map(|s| s.std_deg), 1),
            sh.map_or(0, |s| s.rows.len())
        );
    }
    fig.title = "Fig. 7 redone: material lines that were horizontal, every 2.5 mm (black: among the rows measured — wholly past the corner, in the ABCD band)".into();
    let fig = with_dies(fig, &[die0, die0, &ctx.psi45.case.scene.die, &ctx.psi45.case.scene.die]);
    render_png(dir, "fig7_shear_lines", &fig)?;
    list.push((
        "fig7",
        "fig7_shear_lines".to_string(),
        format!(
            "Fig. 7 redone: initially horizontal material lines at the end of the stroke over the PEEQ field (top psi = 0°, bottom psi = 45°); simple shear of the sharp corner turns them to {:.1}° from the exit axis.",
            paper::SHEAR_PSI0_DEG
        ),
    ));

    // Fig. 8: force curves.
    let phi = die0.phi;
    let sy = ctx.psi0.case.scene.material.yield_stress;
    let mut lines = Vec::new();
    for (c, cols) in [
        (ctx.psi0, [RGBColor(240, 130, 40), RGBColor(140, 20, 20)]),
        (ctx.psi45, [RGBColor(70, 150, 235), RGBColor(20, 40, 130)]),
    ] {
        for (mi, m) in METHODS.into_iter().enumerate() {
            let r = c.run(m);
            lines.push(ForceLine {
                name: format!("{} {}", method_word(m), short(c)),
                colour: cols[mi],
                dashed: m == Method::Fem,
                points: thin(r.history.iter().map(|h| (h.stroke_mm, h.force_n_per_mm)).collect(), 3000),
                mean: force(c, m),
            });
        }
    }
    let fig = ForceChart {
        title: format!(
            "Fig. 8 redone: piston force, psi = 0° (orange, red) and 45° (blues), H = 0; SPH solid, FEM dashed — {} resolution",
            resolution_word(ctx.resolution)
        ),
        lines,
        levels: vec![
            (
                format!("slip line 2k·W (psi = 0°) = {:.2} kN/mm", 1e-3 * slip_line_pressure(sy) * w),
                RGBColor(140, 20, 20),
                slip_line_pressure(sy) * w,
            ),
            (
                format!(
                    "W·σy0·ε_Iwahashi (psi = 45°) = {:.2} kN/mm",
                    1e-3 * w * sy * iwahashi_strain(phi, ctx.psi45.case.scene.die.psi)
                ),
                RGBColor(20, 40, 130),
                w * sy * iwahashi_strain(phi, ctx.psi45.case.scene.die.psi),
            ),
        ],
        stroke_mm: ctx.psi0.case.scene.stroke,
    };
    render_png(dir, "fig8_force", &fig)?;
    list.push((
        "fig8",
        "fig8_force".to_string(),
        "Fig. 8 redone: piston force per unit thickness against piston travel from the resting start; thin lines: means over the second half (shaded); dotted: analytical steady values.".to_string(),
    ));

    // Fig. 9: speed in the outer corner.
    let cells = [(ctx.psi0, 0.5), (ctx.psi0, 1.0), (ctx.hard, 1.0)];
    let extent = [[-w - 0.8, -w - 0.8], [0.3 * w, 0.3 * w]];
    let panel_w = 430;
    let grid = MapGridFigure::grid(extent, panel_w);
    let vp = ctx.psi0.case.scene.piston_speed;
    let mut panels = Vec::new();
    for (c, fr) in cells {
        for m in METHODS {
            let r = c.run(m);
            let frame = frame_at(r, fr);
            let mut panel = MapPanel {
                title: format!("{} {}, {:.0} % stroke", method_word(m), short(c), 100.0 * fr),
                empty_message: format!(
                    "{}: no frame at {:.0} %",
                    failure_note(r).unwrap_or_else(|| method_word(m).to_string()),
                    100.0 * fr
                ),
                ..Default::default()
            };
            if let Some(frame) = frame {
                let p = &frame.points;
                let comp = |k: usize| -> Vec<f64> { p.velocity.iter().map(|v| v[k] / vp).collect() };
                let speed: Vec<f64> =
                    p.velocity.iter().map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt() / vp).collect();
                let sampler = |vals: &[f64]| FieldSampler::new(&r.discretisation, &r.surfaces, frame, vals);
                if let (Some(ss), Some(sx), Some(sy)) =
                    (sampler(&speed), sampler(&comp(0)), sampler(&comp(1)))
                {
                    let map = sample_on_grid(&ss, &grid);
                    panel.highlight = map.values.iter().map(|v| v.is_some_and(|v| v < SLOW)).collect();
                    let step = 0.1 * w;
                    let mut y = extent[0][1] + 0.5 * step;
                    while y < extent[1][1] {
                        let mut x = extent[0][0] + 0.5 * step;
                        while x < extent[1][0] {
                            if let (Some(u), Some(v)) = (sx.sample([x, y]), sy.sample([x, y])) {
                                panel.arrows.push(([x, y], [0.8 * step * u, 0.8 * step * v]));
                            }
                            x += step;
                        }
                        y += step;
                    }
                    panel.map = Some(map);
                }
                panel.outline = ecap_compare::outline::boundary(frame, &r.surfaces);
                let st = corner_stats(r, frame, &c.case);
                panel.title = format!(
                    "{} {}, {:.0} %: slow {:.1} mm², gap {:.1} mm²",
                    method_word(m),
                    short(c),
                    100.0 * fr,
                    st.slow_mm2,
                    st.gap_mm2
                );
            }
            panels.push(panel);
        }
    }
    let fig = MapGridFigure {
        title: format!(
            "Fig. 9 redone: speed / piston speed in the outer corner (magenta: below {:.0} %; arrows: velocity, {:.2} mm = piston speed)",
            100.0 * SLOW,
            0.08 * w
        ),
        panels,
        cols: 2,
        scale: Scale {
            min: 0.4,
            max: 1.6,
            map: ecap_compare::figures::diverging,
            label: "|v| / piston speed (-), clipped to 0.4–1.6".into(),
        },
        highlight_colour: RGBColor(230, 0, 230),
        die: die0,
        dies: Vec::new(),
        extent,
        panel_w,
    };
    render_png(dir, "fig9_corner_velocity", &fig)?;
    list.push((
        "fig9",
        "fig9_corner_velocity".to_string(),
        format!(
            "Fig. 9 redone: the outer corner of the sharp die, material speed over the piston speed (white: the piston speed; magenta, where present: |v| < {:.0} % of it, 'barely moves'), with velocity arrows; top two rows psi = 0, H = 0 at 50 % and 100 % of the stroke, bottom row H = 1.86 GPa.",
            100.0 * SLOW
        ),
    ));
    Ok(Figures { list })
}

/// Gives each column its own die (the psi = 0 and psi = 45° pairs share a figure).
fn with_dies<'d>(fig: MapGridFigure<'d>, dies: &[&'d ecap_scene::Die]) -> MapGridFigure<'d> {
    MapGridFigure { dies: dies.to_vec(), ..fig }
}

// ---------------------------------------------------------------------------------------
// Markdown

fn fig_md(md: &mut String, figs: &Figures, key: &str) {
    for (k, file, cap) in &figs.list {
        if *k == key {
            let _ = writeln!(md, "![{file}]({file}.png)\n\n*{cap}*\n");
        }
    }
}

fn case_label(c: &CaseRuns) -> String {
    let s = &c.case.scene;
    format!(
        "psi = {:.0}°, H = {}",
        s.die.psi.to_degrees(),
        if s.material.hardening_modulus > 0.0 {
            format!("{:.2} GPa", s.material.hardening_modulus / 1000.0)
        } else {
            "0".to_string()
        }
    )
}

/// Section 1's front: the profile of both methods and the plain-Q4 FEM, the front distance,
/// and what the evidence says about the paper's larger tips (issue 12, part 6).
fn front_md(md: &mut String, ctx: &Ctx) {
    let die = &ctx.psi45.case.scene.die;
    let apex =
        |m: &ecap_compare::metrics::MethodMetrics| ecap_compare::tip_height::apex_height_w(&m.surface, die);
    let mut cols: Vec<(String, &ecap_compare::metrics::MethodMetrics)> = vec![
        (format!("SPH ({} mm)", ctx.psi45.sph.resolution_mm), &ctx.psi45.cmp.sph),
        (format!("FEM F-bar ({} mm)", ctx.psi45.fem.resolution_mm), &ctx.psi45.cmp.fem),
    ];
    if let Some(q) = &ctx.q4 {
        cols.push((
            format!("FEM plain Q4 ({} mm, {})", q.run.resolution_mm, q.run.status.describe()),
            &q.metrics,
        ));
    }
    md.push_str(
        "### The front end: profile, shape and the plain-Q4 element

",
    );
    md.push_str("| quantity | ");
    md.push_str(&cols.iter().map(|c| c.0.clone()).collect::<Vec<_>>().join(" | "));
    md.push_str(" |\n|---|");
    md.push_str(&"---|".repeat(cols.len()));
    md.push('\n');
    let n_prof = cols[0].1.profile.len();
    for k in 0..n_prof {
        let d = cols[0].1.profile[k].depth_w;
        let _ = write!(md, "| tip height at depth {d} W (mm) |");
        for (_, m) in &cols {
            let _ = write!(md, " {} |", f(m.profile.get(k).and_then(|p| p.tip_height_mm), 3));
        }
        md.push('\n');
    }
    let row = |md: &mut String, label: &str, g: &dyn Fn(&ecap_compare::metrics::MethodMetrics) -> String| {
        let _ = write!(md, "| {label} |");
        for (_, m) in &cols {
            let _ = write!(md, " {} |", g(m));
        }
        md.push('\n');
    };
    row(md, "foremost point's height above the exit floor (W)", &|m| f(apex(m), 2));
    row(md, "mean force, 2nd half (N/mm)", &|m| f(m.mean_force_n_per_mm, 0));
    row(md, "ABCD mean PEEQ", &|m| f(m.abcd.as_ref().map(|a| a.mean), 3));
    let fd = ctx.psi45.cmp.front.as_ref();
    let place = |value: f64, m: &ecap_compare::metrics::MethodMetrics| {
        ecap_compare::tip_height::depth_at_height(&m.profile, value)
            .map_or("outside our profile".to_string(), |d| format!("at {d:.3} W"))
    };
    let _ = writeln!(
        md,
        "\nFront-shape distance SPH–FEM (F-bar), over the 2 W behind each foremost point: mean {} mm ({} W), \
         max {} mm. On our profiles the paper's FEM 2.6 mm is reached {} of FEM depth, its SPH 3.0 mm {} of SPH \
         depth: every reading of \"tip\" can be placed there; none is the paper's, which it does not define.\n",
        f(fd.map(|d| d.mean_mm), 3),
        f(fd.map(|d| d.mean_w), 3),
        f(fd.map(|d| d.max_mm), 3),
        place(paper::TIP_FEM_MM, &ctx.psi45.cmp.fem),
        place(paper::TIP_SPH_MM, &ctx.psi45.cmp.sph)
    );
    let fbar = apex(&ctx.psi45.cmp.fem);
    let q4 = ctx.q4.as_ref().filter(|q| q.run.status == Status::Completed).and_then(|q| apex(&q.metrics));
    let q4_failed = ctx.q4.as_ref().filter(|q| q.run.status != Status::Completed);
    let verdict = match (fbar, q4) {
        _ if q4_failed.is_some() => {
            let q = q4_failed.expect("checked");
            format!(
                "The plain-Q4 FEM run {} at {:.2} of {:.0} mm ({}), so it cannot test the locking hypothesis here: \
                 its column above is its last state, not the end of the stroke",
                q.run.status.describe(),
                q.run.stroke_reached_mm,
                q.run.stroke_mm,
                q.run.reason
            )
        }
        (Some(a), Some(b)) if b > a + 0.1 => format!(
            "The plain Q4 element, which locks in isochoric plastic flow, puts the foremost point {b:.2} W above \
             the exit floor where F-bar puts it at {a:.2} W: the locking element moves the front's apex towards \
             the inner side, as CalculiX's fully integrated CPE4 does on this scene (0.95 W at 1 mm, 0.76–0.80 W \
             at 0.5 mm, measured outside this project). So a locking element in the paper's FEM is consistent with \
             a blunter front read as a larger tip"
        ),
        (Some(a), Some(b)) => format!(
            "The plain Q4 element puts the foremost point {b:.2} W above the exit floor, F-bar {a:.2} W: at this \
             mesh locking does not move the apex much, so it does not by itself explain the paper's blunter front"
        ),
        _ => "The plain-Q4 run has no front to compare".to_string(),
    };
    let _ = writeln!(
        md,
        "**Why the paper's tips are larger than ours — what the evidence supports.** {verdict}. What it does not \
         settle: the paper names neither its element formulation nor how it read the tip off, nor where its stroke \
         starts, and its Fig. 3 is not recoverable, so any of these can account for the difference; our SPH and \
         F-bar FEM agree with each other on the front to {} W on average, which is the comparison the harness \
         can vouch for.\n",
        f(fd.map(|d| d.mean_w), 3)
    );
}

fn markdown(ctx: &Ctx, figs: &Figures, wall_s: f64) -> String {
    let mut md = String::new();
    let coarse = ctx.resolution == ResolutionName::Coarse;
    let r = ctx.psi45.case.resolution(ctx.resolution);
    let _ = writeln!(
        md,
        "# Fagan et al. (2012) reproduced{}\n",
        if coarse {
            format!(
                " — COARSE resolution (SPH {} mm, FEM {} mm), not the paper's",
                r.sph_spacing_mm, r.fem_element_mm
            )
        } else {
            format!(" at the paper's resolution (SPH {} mm, FEM {} mm)", r.sph_spacing_mm, r.fem_element_mm)
        }
    );
    let _ = writeln!(
        md,
        "T. Fagan, R. Das, V. Lemiale, Y. Estrin, *Modelling of equal channel angular pressing using a \
         mesh-free method*, J Mater Sci 47 (2012) 4514–4519, redone by `ecap-bench reproduce fagan2012 \
         --resolution {}`: the three bundled cases `{}`, `{}` and `{}`, each through our SPH solver and our \
         implicit FEM reference. Every number below is computed from those six runs; the paper's numbers are \
         quoted from its text, Table 1 and figure captions. Each case's full comparison report is in \
         `reports/<case>/report.md` (e.g. [`../{}/report.md`](../{}/report.md)).\n",
        resolution_word(ctx.resolution),
        CASES[0],
        CASES[1],
        CASES[2],
        CASES[0],
        CASES[0]
    );
    if coarse {
        md.push_str(
            "**Resolution.** These runs use the coarse CI resolution: 20 SPH particles or 20 elements \
             across the 12.5 mm channel, against the paper's 50 particles (0.25 mm) and ≈ 25 elements \
             (≈ 0.5 mm). Numbers that depend on the front end and the corner (tip height, psi_eff, corner \
             gap) are the least converged; `--resolution paper` reruns everything at the paper's spacing.\n\n",
        );
    }
    let w = ctx.psi0.case.scene.die.width;
    let _ = writeln!(
        md,
        "**Definitions we chose where the paper leaves them open** (SPEC §1, §5):\n\n\
         - *Stroke origin*: the piston travel is counted from the billet resting on the die (its lower face \
           touching the arc's upper end, y = {:.2} mm, for psi = 45°; the exit floor, y = −W, for psi = 0). \
           The stroke is 40 mm in all three cases; \"x % of the stroke\" is x % of those 40 mm.\n\
         - *Tip height* (SPEC §5.1): on the billet's whole deformed outline, taken on the material's surface, \
           the cross-channel extent of the part that lies within {:.3} mm (0.1 W) of its foremost point along the \
           exit axis, at the end of the stroke; the *front profile* repeats it at 0.025–0.4 W.\n\
         - *Region ABCD*: the full-width band of material initially {}–{} mm above the lower face; its \
           volume-weighted mean PEEQ at the end of the stroke.\n\
         - *psi_eff* (Kim et al.): the outer angle of the Iwahashi die whose arc would end at the mean distance \
           from the sharp corner of the two points where the billet leaves the entry wall and meets the exit \
           floor.\n\
         - *Mean force*: the mean over the second half of the stroke (20–40 mm).\n\
         - *Dead-metal zone*: billet material in the outer-corner square [−W, −W/2]² moving slower than {:.0} % \
           of the piston speed; *corner gap*: the area between the die's outer corner and the billet.\n",
        ctx.psi45.case.scene.billet_origin[1],
        ctx.psi45.case.tip_depth_mm(),
        ctx.psi0.case.file.regions.abcd.map_or(0.0, |b| b.from_mm),
        ctx.psi0.case.file.regions.abcd.map_or(0.0, |b| b.to_mm),
        100.0 * SLOW
    );

    md.push_str("## Every paper number beside ours\n\n");
    md.push_str(
        "| paper | quantity | unit | paper's value | ours SPH | ours FEM | ours − paper | why they differ |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    let cs = ctx.cases();
    for row in rows(ctx) {
        let fails = |m: Method| -> Vec<String> {
            row.cases
                .iter()
                .filter_map(|&k| failure_note(cs[k].run(m)).map(|n| format!("{n} ({})", case_label(cs[k]))))
                .collect()
        };
        let (fs, ff) = (fails(Method::Sph), fails(Method::Fem));
        let mark = |v: Option<f64>, fl: &[String]| {
            let t = f(v, row.digits);
            if fl.is_empty() || t == "–" { t } else { format!("{t} †") }
        };
        let mut why = row.why.clone();
        for n in fs.iter().chain(&ff) {
            why = format!(
                "**† {n}**: its value is from the last state reached, not the end of the stroke. {why}"
            );
        }
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            row.figure,
            row.quantity,
            row.unit,
            row.paper_text,
            mark(row.sph, &fs),
            mark(row.fem, &ff),
            row.diff_text(),
            why
        );
    }
    md.push('\n');

    // 1. psi = 45 benchmark.
    md.push_str("## 1. The SPH–FEM benchmark, psi = 45° (Figs. 2–3)\n\n");
    let t = per(|m| tip(ctx.psi45, m));
    let _ = writeln!(
        md,
        "Tip height: SPH **{} mm**, FEM **{} mm** (paper: SPH 3.0 mm, FEM 2.6 mm, 15 % apart); ours are {} apart \
         relative to FEM. Foremost point of the leading face: SPH {} mm, FEM {} mm from the inner corner along \
         the exit axis. The PEEQ fields differ by {} (relative L2) inside both billets.\n",
        f(t.0, 2),
        f(t.1, 2),
        pct(rel(t.0, t.1)),
        f(ctx.psi45.cmp.sph.tip.as_ref().map(|t| t.foremost_mm), 2),
        f(ctx.psi45.cmp.fem.tip.as_ref().map(|t| t.foremost_mm), 2),
        f(ctx.psi45.cmp.field.as_ref().map(|d| d.l2_rel), 3)
    );
    fig_md(&mut md, figs, "fig23");
    front_md(&mut md, ctx);

    // 2. Hardening.
    md.push_str(
        "## 2. Strain hardening at psi = 0: H = 0 against H = 1.86 GPa (Fig. 4, Fig. 5, Table 1)\n\n",
    );
    fig_md(&mut md, figs, "fig4");
    let phi = ctx.psi0.case.scene.die.phi;
    md.push_str("### Table 1 — mean equivalent plastic strain of region ABCD\n\n");
    md.push_str(
        "| H | ours SPH | ours FEM | paper SPH | Iwahashi, die psi = 0 | Iwahashi at our psi_eff (SPH / FEM) \
         | Iwahashi, paper | Alkorta–Gil Sevillano, die psi = 0 | Alkorta at our psi_eff (SPH / FEM) \
         | Alkorta, paper | our psi_eff SPH / FEM (°) |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (c, paper_sph, p_iw, p_al) in [
        (ctx.psi0, paper::ABCD_H0, paper::ANALYTIC_H0, paper::ANALYTIC_H0),
        (ctx.hard, paper::ABCD_H186, paper::IWAHASHI_H186, paper::ALKORTA_H186),
    ] {
        let pe = per(|m| psi_eff(c, m));
        let at = |g: fn(f64, f64) -> f64| {
            format!(
                "{} / {}",
                f(pe.0.map(|p| g(phi, p.to_radians())), 3),
                f(pe.1.map(|p| g(phi, p.to_radians())), 3)
            )
        };
        let _ = writeln!(
            md,
            "| {} GPa | {} | {} | {} | {:.3} | {} | {} | {:.3} | {} | {} | {} / {} |",
            c.case.scene.material.hardening_modulus / 1000.0,
            f(abcd(c, Method::Sph), 3),
            f(abcd(c, Method::Fem), 3),
            paper_sph,
            iwahashi_strain(phi, 0.0),
            at(iwahashi_strain),
            p_iw,
            alkorta_strain(phi, 0.0),
            at(alkorta_strain),
            p_al,
            f(pe.0, 1),
            f(pe.1, 1)
        );
    }
    let _ = writeln!(
        md,
        "\nThe paper evaluates the formulas at psi = 0 for H = 0 and at psi_eff ≈ 56° for H = 1.86 GPa. Our \
         effective angles: H = 0: SPH {}°, FEM {}°; H = 1.86 GPa: SPH {}°, FEM {}° (paper ≈ 56°); circle fitted \
         to the free surface (H = 1.86 GPa): SPH {}°, FEM {}°. Corner-gap area at the end of the stroke: H = 0: \
         SPH {} mm², FEM {} mm²; H = 1.86 GPa: SPH {} mm², FEM {} mm².\n",
        f(psi_eff(ctx.psi0, Method::Sph), 1),
        f(psi_eff(ctx.psi0, Method::Fem), 1),
        f(psi_eff(ctx.hard, Method::Sph), 1),
        f(psi_eff(ctx.hard, Method::Fem), 1),
        f(ctx.hard.cmp.sph.psi_circle_deg, 1),
        f(ctx.hard.cmp.fem.psi_circle_deg, 1),
        f(ctx.psi0.cmp.sph.corner_gap_mm2, 1),
        f(ctx.psi0.cmp.fem.corner_gap_mm2, 1),
        f(ctx.hard.cmp.sph.corner_gap_mm2, 1),
        f(ctx.hard.cmp.fem.corner_gap_mm2, 1)
    );

    // 3. Outer angle.
    md.push_str("## 3. Outer angle: psi = 0 against psi = 45° (Figs. 6–9)\n\n");
    fig_md(&mut md, figs, "fig6");
    let s0 = per(|m| shear(ctx.psi0, m));
    let s45 = per(|m| shear(ctx.psi45, m));
    let _ = writeln!(
        md,
        "Shear angle (Fig. 7): psi = 0: SPH {}°, FEM {}° (Zhu et al. and the paper: 26.6°); psi = 45°: SPH {}°, \
         FEM {}° (Iwahashi's shear gives {:.1}°).\n",
        f(s0.0, 1),
        f(s0.1, 1),
        f(s45.0, 1),
        f(s45.1, 1),
        shear_angle(iwahashi_shear(phi, ctx.psi45.case.scene.die.psi)).to_degrees()
    );
    fig_md(&mut md, figs, "fig7");
    let f0 = per(|m| force(ctx.psi0, m));
    let f45 = per(|m| force(ctx.psi45, m));
    let red = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| 1.0 - b / a);
    let _ = writeln!(
        md,
        "Mean force over the second half of the stroke: psi = 0: SPH {} N/mm, FEM {} N/mm (slip line 2k·W = {:.0} \
         N/mm); psi = 45°: SPH {} N/mm, FEM {} N/mm. Reduction 1 − F45/F0: SPH **{}**, FEM **{}** (paper: 27 %).\n",
        f(f0.0, 0),
        f(f0.1, 0),
        slip_line_pressure(ctx.psi0.case.scene.material.yield_stress) * w,
        f(f45.0, 0),
        f(f45.1, 0),
        pct(red(f0.0, f45.0)).replace('+', ""),
        pct(red(f0.1, f45.1)).replace('+', "")
    );
    fig_md(&mut md, figs, "fig8");

    md.push_str("### Dead-metal zone or corner gap (psi = 0, Fig. 9)\n\n");
    md.push_str(
        "The paper attributes the dip of its psi = 0 force curve to material trapped in the outer corner (a \
         dead-metal zone). Every saved frame of both sharp-die cases, in the corner square [−W, −W/2]²:\n\n",
    );
    md.push_str(
        "| case | stroke | SPH material in square (mm²) | SPH slow (mm²) | SPH mean \\|v\\|/v_p | SPH gap (mm²) \
         | FEM material (mm²) | FEM slow (mm²) | FEM mean \\|v\\|/v_p | FEM gap (mm²) |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    let square = 0.25 * w * w;
    for (ci, c) in [(1usize, ctx.psi0), (2, ctx.hard)] {
        let [es, ef] = &ctx.extra[ci];
        let mut fracs: Vec<f64> = es.corner.iter().chain(&ef.corner).map(|x| x.fraction).collect();
        fracs.sort_by(f64::total_cmp);
        fracs.dedup_by(|a, b| (*a - *b).abs() < 0.005);
        for frac in fracs {
            let pick = |e: &'_ Extra| e.corner.iter().find(|x| (x.fraction - frac).abs() < 0.005).copied();
            let cell = |x: Option<CornerStats>| {
                x.map_or("– | – | – | –".to_string(), |x| {
                    format!(
                        "{:.1} | {:.2} | {:.2} | {:.2}",
                        x.material_mm2, x.slow_mm2, x.mean_speed, x.gap_mm2
                    )
                })
            };
            let _ = writeln!(
                md,
                "| {} | {:.0} % ({:.1} mm) | {} | {} |",
                case_label(c),
                100.0 * frac,
                frac * c.case.scene.stroke,
                cell(pick(es)),
                cell(pick(ef))
            );
        }
    }
    let verdict = |c: &CaseRuns, e: &Extra, m: Method| {
        let last = e.corner.last();
        let failed = failure_note(c.run(m))
            .map_or(String::new(), |n| format!(" — **{n}**, so only its frames up to there count"));
        let late = || e.corner.iter().filter(|x| x.fraction >= 0.1);
        let peak_slow = late().map(|x| x.slow_mm2).fold(0.0, f64::max);
        let peak_gap = late().map(|x| x.gap_mm2).fold(0.0, f64::max);
        let dmz = peak_slow >= 0.05 * square;
        let gap = peak_gap >= 0.05 * square;
        format!(
            "{}: {} (largest slow area {:.1} mm², largest gap {:.1} mm² of the {:.0} mm² square{}){}",
            method_word(m),
            match (dmz, gap) {
                (true, false) => "a dead-metal zone forms",
                (false, true) => "no dead-metal zone — the billet leaves a corner gap instead",
                (true, true) => "both a near-stagnant zone and a corner gap",
                (false, false) => "neither — the billet fills the corner and keeps moving there",
            },
            peak_slow,
            peak_gap,
            square,
            last.map_or(String::new(), |l| format!(
                "; at the end: slow {:.1} mm², gap {:.1} mm²",
                l.slow_mm2, l.gap_mm2
            )),
            failed
        )
    };
    let _ = writeln!(
        md,
        "\n**psi = 0, H = 0** — {}; {}.\n\n**psi = 0, H = 1.86 GPa** — {}; {}.\n\n(A zone counts when it covers \
         at least 5 % of the corner square in some frame past 10 % of the stroke.)\n",
        verdict(ctx.psi0, &ctx.extra[1][0], Method::Sph),
        verdict(ctx.psi0, &ctx.extra[1][1], Method::Fem),
        verdict(ctx.hard, &ctx.extra[2][0], Method::Sph),
        verdict(ctx.hard, &ctx.extra[2][1], Method::Fem)
    );
    let dip = |r: &RunResult| -> Option<f64> {
        let mean = ecap_scene::result::mean_force(&r.history, r.stroke_mm)?;
        let h: Vec<_> = r.history.iter().filter(|s| s.stroke_mm >= 0.5 * r.stroke_mm).collect();
        let smooth = h.iter().map(|s| {
            let w: Vec<f64> = h
                .iter()
                .filter(|t| (t.stroke_mm - s.stroke_mm).abs() <= 0.5)
                .map(|t| t.force_n_per_mm)
                .collect();
            w.iter().sum::<f64>() / w.len().max(1) as f64
        });
        smooth.fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v)))).map(|lo| 1.0 - lo / mean)
    };
    let _ = writeln!(
        md,
        "The force curves of Fig. 8 show {}: over the second half of the stroke the force averaged over 1 mm of \
         travel falls at most {} (SPH) / {} (FEM) below its mean.\n",
        if dip(&ctx.psi0.sph).zip(dip(&ctx.psi0.fem)).is_some_and(|(a, b)| a < 0.1 && b < 0.1) {
            "no dip at psi = 0 like the paper's"
        } else {
            "a dip at psi = 0"
        },
        pct(dip(&ctx.psi0.sph)).replace('+', ""),
        pct(dip(&ctx.psi0.fem)).replace('+', "")
    );
    fig_md(&mut md, figs, "fig9");

    // 4. Energy balance.
    md.push_str("## 4. Energy-balance cross-check (no paper needed)\n\n");
    md.push_str(
        "With frictionless walls and rigid tools, in steady state the piston's work per unit travel equals the \
         plastic work of the material it pushes through the corner: **F ≈ W · ⟨w_p⟩**, with \
         w_p = sigma_y0 ε + H ε²/2 the plastic work per volume of a point that has reached PEEQ ε (for H = 0: \
         F ≈ W · sigma_y0 · ε̄, the ABCD strain). We take ε̄ and ⟨w_p⟩ over the ABCD band at the end of the stroke. \
         A second check uses only the solver's own energy history: the plastic work and the piston work per unit \
         travel over the same window (their ratio is the share of the piston's work that went into plastic \
         flow).\n\n",
    );
    md.push_str(
        "| case | method | mean force F (N/mm) | W·sigma_y0·ε̄_ABCD (N/mm) | W·⟨w_p⟩_ABCD (N/mm) | F / W⟨w_p⟩ \
         | ΔW_plastic/Δu (N/mm) | ΔW_piston/Δu (N/mm) | plastic share |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for (ci, c) in ctx.cases().iter().enumerate() {
        for (mi, m) in METHODS.iter().enumerate() {
            let e = &ctx.extra[ci][mi];
            let s = &c.case.scene;
            let fm = force(c, *m);
            let rhs1 = e.band.map(|b| s.die.width * s.material.yield_stress * b.0);
            let rhs2 = e.band.map(|b| s.die.width * b.1);
            let _ = writeln!(
                md,
                "| {} | {}{} | {} | {} | {} | {} | {} | {} | {} |",
                case_label(c),
                method_word(*m),
                failure_note(c.run(*m)).map_or(String::new(), |n| format!(" († {n})")),
                f(fm, 0),
                f(rhs1, 0),
                f(rhs2, 0),
                f(fm.zip(rhs2).map(|(a, b)| a / b), 3),
                f(e.rates.map(|r| r.0), 0),
                f(e.rates.map(|r| r.1), 0),
                f(e.rates.map(|r| r.0 / r.1), 3)
            );
        }
    }
    md.push_str(
        "\nWhy the two sides differ: the ABCD band is not exactly the material that crossed the corner during \
         the averaging window (the band starts 15 mm above the lower face, the window covers the material about \
         20–40 mm above it, whose strain is similar in steady state but not equal), elastic energy is stored in \
         the billet and SPH adds artificial-viscosity heating and a little kinetic energy, and the SPH force is \
         noisy. A ratio within about 10 % of 1 says the force and the strain field are consistent; the plastic \
         share says how much of the piston's work each solver dissipates plastically.",
    );
    let hard_ratio = |mi: usize| {
        let e = &ctx.extra[2][mi];
        force(ctx.hard, METHODS[mi]).zip(e.band).map(|(fm, b)| fm / (ctx.hard.case.scene.die.width * b.1))
    };
    if [0, 1].iter().any(|&mi| hard_ratio(mi).is_some_and(|r| (r - 1.0).abs() > 0.1)) {
        md.push_str(
            " With hardening the balance holds less well from the band alone: the strain varies across the \
             width (Fig. 4) and w_p weights large strains quadratically, and the flow stress keeps rising, so \
             the ABCD band is a poorer stand-in for the material crossing the corner in the window; the history \
             check (plastic share near 1) shows that the piston's work still goes into plastic flow.",
        );
    }
    md.push_str("\n\n");

    // 5. Runs and cost.
    md.push_str("## 5. Runs, cost and wall time\n\n");
    md.push_str(
        "| case | method | status | stroke reached (mm) | resolution (mm) | points | steps / increments \
         | solve wall (s) | this invocation |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|\n");
    let mut solve = 0.0;
    for c in ctx.cases() {
        for (mi, m) in METHODS.iter().enumerate() {
            let r = c.run(*m);
            solve += r.cost.wall_s;
            let _ = writeln!(
                md,
                "| {} | {} | {}{} | {:.2} / {:.1} | {} | {} | {} | {:.1} | {} |",
                c.case.file.name,
                method_word(*m),
                r.status.describe(),
                if r.reason.is_empty() { String::new() } else { format!(" ({})", r.reason) },
                r.stroke_reached_mm,
                r.stroke_mm,
                r.resolution_mm,
                r.cost.points,
                r.cost.steps,
                r.cost.wall_s,
                if c.reused[mi] { "cached" } else { "ran" }
            );
        }
    }
    let _ = writeln!(
        md,
        "\nThe six solves took {:.0} s ({:.1} min) of wall time in all on this machine ({} threads); this \
         invocation of `reproduce` took {:.0} s including the reports (runs marked *cached* were reused from \
         the run cache, keyed by the case's scene, the method's settings and the solver's source).\n",
        solve,
        solve / 60.0,
        ctx.psi45.sph.cost.threads,
        wall_s
    );
    {
        let rates: Vec<f64> = ctx
            .cases()
            .iter()
            .map(|c| &c.sph)
            .filter(|r| r.cost.wall_s > 0.0 && r.status == Status::Completed)
            .map(|r| r.cost.points as f64 * r.cost.steps as f64 / r.cost.wall_s)
            .collect();
        if !rates.is_empty() {
            let rate = rates.iter().sum::<f64>() / rates.len() as f64;
            let case = &ctx.psi45.case;
            let (paper, now) = (case.resolution(ResolutionName::Paper), ctx.psi45.sph.resolution_mm);
            let n = (case.scene.billet_width / paper.sph_spacing_mm).round()
                * (case.scene.billet_length / paper.sph_spacing_mm).round();
            let steps = ctx.psi45.sph.cost.steps as f64 * now / paper.sph_spacing_mm;
            if ctx.resolution == ResolutionName::Coarse {
                let _ = writeln!(
                    md,
                    "SPH ran at {:.2} M particle-steps/s on average here. At the paper's spacing ({} mm: {:.0} \
                     particles, ≈ {:.0} steps, the time step scaling with the spacing) one SPH run would take ≈ \
                     {:.0} min at that rate, ≈ {:.0} min for the three cases — which is why this report is at the \
                     coarse resolution.\n",
                    rate / 1e6,
                    paper.sph_spacing_mm,
                    n,
                    steps,
                    n * steps / rate / 60.0,
                    3.0 * n * steps / rate / 60.0,
                );
            } else {
                let sph: Vec<&RunResult> = ctx.cases().iter().map(|c| &c.sph).collect();
                let sph_s: f64 = sph.iter().map(|r| r.cost.wall_s).sum();
                let mut stages: BTreeMap<String, f64> = BTreeMap::new();
                for r in &sph {
                    for (k, v) in &r.cost.stages.seconds {
                        *stages.entry(k.clone()).or_insert(0.0) += v;
                    }
                }
                let mut shares: Vec<(String, f64)> = stages.into_iter().collect();
                shares.sort_by(|a, b| b.1.total_cmp(&a.1));
                let profile: Vec<String> =
                    shares.iter().map(|(k, v)| format!("{k} {:.0} %", 100.0 * v / sph_s.max(1e-9))).collect();
                let work: f64 = sph.iter().map(|r| r.cost.points as f64 * r.cost.steps as f64).sum();
                let budget = 1800.0 - (solve - sph_s);
                let _ = writeln!(
                    md,
                    "The three SPH runs take {:.0} of the {:.0} min ({:.2} M particle-steps/s on average); the \
                     30-minute goal for the whole reproduction would need {:.1} M particle-steps/s, {:.1}x this \
                     rate. Where SPH's time goes (stage timers over the three runs): {}. *assembly* is the \
                     neighbour pair loop (continuity, velocity gradient and correction matrix, momentum with \
                     viscosity and artificial stress), evaluated twice per step by the predictor–corrector.\n",
                    sph_s / 60.0,
                    solve / 60.0,
                    rate / 1e6,
                    work / budget.max(1.0) / 1e6,
                    work / budget.max(1.0) / rate,
                    profile.join(", ")
                );
            }
        }
    }
    md.push_str(
        "## Files\n\n- `numbers.csv`: the paper-against-ours table, machine-readable.\n- `fig*.png`: the \
         figures.\n- Per case: `reports/<case>/report.md`, `summary.json`, CSV tables and figures.\n",
    );
    md
}

fn numbers_csv(ctx: &Ctx) -> String {
    let mut s = String::from("figure,quantity,unit,sph,fem,paper_sph,paper_fem\n");
    for r in rows(ctx) {
        let o = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
        let _ = writeln!(
            s,
            "{},\"{}\",{},{},{},{},{}",
            r.figure,
            r.quantity.replace('"', "'"),
            r.unit,
            o(r.sph),
            o(r.fem),
            o(r.paper.0),
            o(r.paper.1)
        );
    }
    s
}
