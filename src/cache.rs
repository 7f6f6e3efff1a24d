//! The run cache: one self-describing JSON entry per run, keyed on what decides the result.
//!
//! Key = SHA-256 of the entry schema, the method, its solver revision (the content hash of
//! its crates' source, [`crate::revision`], baked in at build time), the scene tables of the
//! case (die, billet, material, process, and contact when it has friction) and the method's settings at the run's resolution.
//! Reports, gates, references and descriptions are not in it, so editing them, or rebuilding
//! after a change to `compare/` or `src/`, reuses every run. Entries are written atomically
//! (temporary file, rename), one file each, so processes sharing a folder never clash.

use crate::revision::hex;
use anyhow::{Context, Result};
use ecap_scene::{Case, Method, RunResult};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Version of the entry layout; bump it when [`Entry`] or `RunResult` changes shape.
pub const ENTRY_SCHEMA: u32 = 1;

/// The solver revision compiled into this binary for `method`.
pub fn revision(method: Method) -> &'static str {
    match method {
        Method::Sph => env!("ECAP_SPH_REVISION"),
        Method::Fem => env!("ECAP_FEM_REVISION"),
    }
}

/// The cache folder: `$ECAP_BENCH_CACHE` if set, else `out/cache` (not committed).
pub fn default_dir() -> PathBuf {
    std::env::var_os("ECAP_BENCH_CACHE").map_or_else(|| PathBuf::from("out").join("cache"), PathBuf::from)
}

/// What decides a result, in canonical (serialised) form: the key is its hash.
#[derive(Serialize)]
struct KeyInput<'a> {
    schema: u32,
    method: &'static str,
    revision: &'a str,
    resolution_mm: f64,
    die: &'a ecap_scene::case::DieSpec,
    billet: &'a ecap_scene::case::BilletSpec,
    material: &'a ecap_scene::case::MaterialSpec,
    process: &'a ecap_scene::case::ProcessSpec,
    #[serde(skip_serializing_if = "ecap_scene::case::ContactSpec::is_frictionless")]
    contact: &'a ecap_scene::case::ContactSpec,
    settings: serde_json::Value,
}

/// The method's settings of `case` as the case file gives them (the resolution, which the
/// file does not serialise, is keyed beside them).
pub fn settings(case: &Case, method: Method) -> Result<serde_json::Value> {
    Ok(match method {
        Method::Sph => serde_json::to_value(&case.file.sph)?,
        Method::Fem => serde_json::to_value(&case.file.fem)?,
    })
}

/// The cache key of `method` on `case` at `resolution_mm` with the given solver revision.
pub fn key_with_revision(case: &Case, method: Method, resolution_mm: f64, revision: &str) -> Result<String> {
    let f = &case.file;
    let input = KeyInput {
        schema: ENTRY_SCHEMA,
        method: method.name(),
        revision,
        resolution_mm,
        die: &f.die,
        billet: &f.billet,
        material: &f.material,
        process: &f.process,
        contact: &f.contact,
        settings: settings(case, method)?,
    };
    let text = serde_json::to_string(&input).context("serialising the cache key")?;
    Ok(hex(&Sha256::digest(text.as_bytes()))[..32].to_string())
}

/// The cache key with this binary's solver revision.
pub fn key(case: &Case, method: Method, resolution_mm: f64) -> Result<String> {
    key_with_revision(case, method, resolution_mm, revision(method))
}

/// One cached run.
#[derive(Serialize, Deserialize)]
pub struct Entry {
    /// [`ENTRY_SCHEMA`] when written.
    pub schema: u32,
    /// The key the entry was stored under.
    pub key: String,
    /// The solver revision that produced it (or, adopted, the one that reproduces it).
    pub revision: String,
    /// The revision that computed the run when it was adopted by a later one that
    /// reproduces that revision's runs bit for bit ([`crate::adopt`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adopted_from: Option<String>,
    /// The case file the run was made from (variants included), so the entry can be re-keyed
    /// and re-run without the file (absent in entries written before it was kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub case_file: Option<ecap_scene::CaseFile>,
    /// The run.
    pub result: RunResult,
}

/// The entry file of `key` in `dir`.
pub fn entry_path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("{key}.json"))
}

/// What [`load`] found.
pub enum Lookup {
    /// A valid entry under the key.
    Hit(Box<RunResult>),
    /// No entry.
    Miss,
    /// An entry that cannot be trusted (unreadable, truncated, another key or schema).
    Corrupt(String),
}

/// Reads the entry of `key` in `dir`; anything short of a complete, matching entry is not trusted.
pub fn load(dir: &Path, key: &str) -> Lookup {
    let path = entry_path(dir, key);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Lookup::Miss,
        Err(e) => return Lookup::Corrupt(format!("{}: {e}", path.display())),
    };
    match serde_json::from_slice::<Entry>(&bytes) {
        Ok(e) if e.schema == ENTRY_SCHEMA && e.key == key => Lookup::Hit(Box::new(e.result)),
        Ok(e) => Lookup::Corrupt(format!(
            "{}: stored under key {} schema {}, expected {key} schema {ENTRY_SCHEMA}",
            path.display(),
            e.key,
            e.schema
        )),
        Err(e) => Lookup::Corrupt(format!("{}: {e}", path.display())),
    }
}

/// Stores `result` of `case` under `key` in `dir` atomically.
pub fn store(dir: &Path, key: &str, case: &Case, result: &RunResult) -> Result<()> {
    store_entry(dir, key, Some(case), result, None)
}

/// Stores `result`, computed by revision `from`, under this binary's `key` ([`crate::adopt`]).
pub fn store_adopted(dir: &Path, key: &str, case: &Case, result: &RunResult, from: &str) -> Result<()> {
    store_entry(dir, key, Some(case), result, Some(from.to_string()))
}

fn store_entry(
    dir: &Path,
    key: &str,
    case: Option<&Case>,
    result: &RunResult,
    adopted_from: Option<String>,
) -> Result<()> {
    let entry = Entry {
        schema: ENTRY_SCHEMA,
        key: key.to_string(),
        revision: revision(result.method).to_string(),
        adopted_from,
        case_file: case.map(|c| c.file.clone()),
        result: result.clone(),
    };
    let path = entry_path(dir, key);
    ecap_scene::io::write_atomic(&path, &serde_json::to_vec(&entry)?)
        .with_context(|| format!("writing the cache entry {}", path.display()))
}

/// One line of `ecap-bench cache list`.
pub struct Listed {
    /// Entry file.
    pub path: PathBuf,
    /// File size, bytes.
    pub bytes: u64,
    /// The entry, or why it cannot be read.
    pub entry: std::result::Result<Entry, String>,
}

impl Listed {
    /// Whether this binary's solvers would produce the entry (its revision and schema are current).
    pub fn current(&self) -> bool {
        self.entry.as_ref().is_ok_and(|e| e.schema == ENTRY_SCHEMA && e.revision == revision(e.result.method))
    }
}

/// Every `*.json` entry in `dir`, sorted by file name (an absent folder lists nothing).
pub fn list(dir: &Path) -> Result<Vec<Listed>> {
    let mut out = Vec::new();
    let read = match std::fs::read_dir(dir) {
        Ok(r) => r,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(e).with_context(|| format!("reading {}", dir.display())),
    };
    for e in read.flatten() {
        let path = e.path();
        if path.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let bytes = e.metadata().map(|m| m.len()).unwrap_or(0);
        let entry = std::fs::read(&path)
            .map_err(|e| e.to_string())
            .and_then(|b| serde_json::from_slice::<Entry>(&b).map_err(|e| e.to_string()));
        out.push(Listed { path, bytes, entry });
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(out)
}

/// Every `*.ckpt` checkpoint in `dir` with its size, sorted by file name.
pub fn checkpoints(dir: &Path) -> Vec<(PathBuf, u64)> {
    let mut out: Vec<(PathBuf, u64)> = std::fs::read_dir(dir)
        .map(|read| {
            read.flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "ckpt"))
                .map(|e| (e.path(), e.metadata().map(|m| m.len()).unwrap_or(0)))
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

/// Removes the entries no current source can produce (stale revision or schema, unreadable),
/// the checkpoints no current source wrote or whose run is stored, and any temporary files
/// left by interrupted writes; returns what was removed.
pub fn prune(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut removed = Vec::new();
    for l in list(dir)? {
        if !l.current() {
            std::fs::remove_file(&l.path).with_context(|| format!("removing {}", l.path.display()))?;
            removed.push(l.path);
        }
    }
    if let Ok(read) = std::fs::read_dir(dir) {
        for e in read.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let stale_checkpoint = e.path().extension().is_some_and(|x| x == "ckpt")
                && (!crate::checkpoint::current(&e.path()) || e.path().with_extension("json").exists());
            if (name.starts_with('.') && name.contains(".tmp-")) || stale_checkpoint {
                std::fs::remove_file(e.path()).with_context(|| format!("removing {}", e.path().display()))?;
                removed.push(e.path());
            }
        }
    }
    Ok(removed)
}
