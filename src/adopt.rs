//! Adopting the cached runs of an earlier solver revision that this binary reproduces bit
//! for bit.
//!
//! A change that leaves a method's results untouched (a refactor, a new option that is off
//! by default) still moves its source revision ([`crate::revision`]) and so re-keys every
//! cached run, the hour-long references included. Adoption re-runs the earlier revision's
//! cheap entries with this binary; only if every one comes out identical (everything but the
//! wall times, memory and thread count) are all of that revision's entries stored again under
//! this binary's keys, each marked with the revision that computed it.

use crate::cache::{self, Entry};
use crate::runner::{RunOptions, run_method};
use anyhow::{Result, bail};
use ecap_scene::{Case, Method, RunResult};
use std::path::Path;

/// What an adoption did.
#[derive(Debug, Default)]
pub struct Adoption {
    /// The earlier revision, in full.
    pub from: String,
    /// The runs re-computed and found identical: (case, resolution mm, wall s of the re-run).
    pub verified: Vec<(String, f64, f64)>,
    /// The entries stored under this binary's keys, the verified ones included: (case,
    /// resolution mm, their wall s).
    pub adopted: Vec<(String, f64, f64)>,
    /// Entries of the revision left alone, with the reason: (case, resolution mm, reason).
    pub skipped: Vec<(String, f64, String)>,
}

/// The result with what may differ between identical runs removed: wall times, peak memory
/// and the thread count.
fn reproducible(r: &RunResult) -> Result<serde_json::Value> {
    let mut v = serde_json::to_value(r)?;
    if let Some(cost) = v.get_mut("cost").and_then(|c| c.as_object_mut()) {
        for k in ["wall_s", "peak_memory_bytes", "threads", "stages"] {
            cost.remove(k);
        }
    }
    Ok(v)
}

/// The path of the first place where `a` and `b` differ (`None`: equal).
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, path: &str) -> Option<String> {
    use serde_json::Value::{Array, Object};
    match (a, b) {
        (Object(x), Object(y)) => x.keys().chain(y.keys()).find_map(|k| match (x.get(k), y.get(k)) {
            (Some(p), Some(q)) => first_difference(p, q, &format!("{path}.{k}")),
            _ => Some(format!("{path}.{k} (present in one only)")),
        }),
        (Array(x), Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{path}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!("{path}: {} against {}", short(a), short(b))),
    }
}

fn short(v: &serde_json::Value) -> String {
    let s = v.to_string();
    if s.len() > 60 { format!("{}…", &s[..60]) } else { s }
}

/// An entry of the earlier revision with its case and this binary's key for it.
struct Candidate {
    entry: Entry,
    case: Case,
    key: String,
}

/// Adopts the `method` entries in `dir` of the one stale revision starting with `from`: the
/// entries that took at most `verify_under_s` seconds are re-run (in the current thread
/// pool) and must come out identical; then every entry of that revision whose case (the one
/// the entry keeps, else the named case file) still gives its key is stored under this
/// binary's key. Nothing is stored if any re-run
/// differs.
pub fn adopt(dir: &Path, method: Method, from: &str, verify_under_s: f64, quiet: bool) -> Result<Adoption> {
    let current = cache::revision(method);
    let entries: Vec<Entry> = cache::list(dir)?
        .into_iter()
        .filter_map(|l| l.entry.ok())
        .filter(|e| e.result.method == method && e.revision != current && e.revision.starts_with(from))
        .collect();
    let mut revisions: Vec<&str> = entries.iter().map(|e| e.revision.as_str()).collect();
    revisions.sort_unstable();
    revisions.dedup();
    let from = match revisions[..] {
        [] => bail!("no {method} entry of a revision starting with `{from}` in {}", dir.display()),
        [r] => r.to_string(),
        _ => bail!(
            "`{from}` matches {} {method} revisions ({}): give more of it",
            revisions.len(),
            revisions.join(", ")
        ),
    };
    let mut out = Adoption { from: from.clone(), ..Adoption::default() };
    let mut candidates = Vec::new();
    for entry in entries {
        let (name, h) = (entry.result.case.clone(), entry.result.resolution_mm);
        let case = match &entry.case_file {
            Some(file) => ecap_scene::validate::validate(file, &name).map(|scene| Case {
                file: file.clone(),
                origin: format!("cache:{name}"),
                scene,
            }),
            None => ecap_scene::resolve_case(&name),
        };
        let case = match case {
            Ok(c) => c,
            Err(e) => {
                out.skipped.push((name, h, format!("case not found or no longer valid ({e})")));
                continue;
            }
        };
        if cache::key_with_revision(&case, method, h, &from)? != entry.key {
            out.skipped.push((name, h, "a variant of the case, or the case file changed since".into()));
            continue;
        }
        let key = cache::key(&case, method, h)?;
        candidates.push(Candidate { entry, case, key });
    }
    let mut cheap: Vec<&Candidate> =
        candidates.iter().filter(|c| c.entry.result.cost.wall_s <= verify_under_s).collect();
    if cheap.is_empty() {
        bail!(
            "no {method} entry of {from} took at most {verify_under_s} s, so none can be re-run to verify it; raise --verify-under"
        );
    }
    cheap.sort_by(|a, b| a.entry.result.cost.wall_s.total_cmp(&b.entry.result.cost.wall_s));
    for c in &cheap {
        let r = &c.entry.result;
        let opts = RunOptions { resolution_mm: r.resolution_mm, quiet, fresh: true, cache_dir: None };
        let again = run_method(&c.case, method, &opts)?;
        if let Some(diff) = first_difference(&reproducible(r)?, &reproducible(&again)?, "result") {
            bail!(
                "{} {method} at {} mm is not reproduced by this binary ({diff}): revision {from} is not adopted",
                r.case,
                r.resolution_mm
            );
        }
        out.verified.push((r.case.clone(), r.resolution_mm, again.cost.wall_s));
    }
    // The earlier runs themselves are stored, the verified ones too: their wall times and
    // memory were measured alone, the re-runs' inside this process.
    for c in &candidates {
        let r = &c.entry.result;
        if matches!(cache::load(dir, &c.key), cache::Lookup::Hit(_)) {
            out.skipped.push((r.case.clone(), r.resolution_mm, "this binary's entry exists".into()));
            continue;
        }
        cache::store_adopted(dir, &c.key, &c.case, r, &from)?;
        out.adopted.push((r.case.clone(), r.resolution_mm, r.cost.wall_s));
    }
    Ok(out)
}
