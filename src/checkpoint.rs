//! Checkpoints of long runs, beside their cache entry (`<cache>/<key>.ckpt`): the solver's
//! state, written atomically (temporary file, rename) every `$ECAP_BENCH_CHECKPOINT_S`
//! seconds of wall time (default 600; 0: only on a signal) and when SIGTERM or SIGINT arrives,
//! after which the run stops and the process exits [`EXIT_STOPPED`]. The same run requested
//! again (same cache key) resumes from it; it is removed once the run's entry is stored.
//!
//! File: [`MAGIC`], the SHA-256 of the body, then the body: a postcard [`Head`] (layout
//! version, key, method, solver revision) followed by the postcard state. A file whose
//! digest, head or state does not check out is reported and ignored, never trusted.

use crate::cache::revision;
use anyhow::{Context, Result};
use ecap_scene::{CaseError, Control, Directive, Method};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// Exit code of a run stopped by SIGTERM or SIGINT after writing its checkpoint (sysexits'
/// EX_TEMPFAIL: run the same command again to resume).
pub const EXIT_STOPPED: u8 = 75;
/// Environment variable with the checkpoint interval, seconds of wall time.
pub const INTERVAL_ENV: &str = "ECAP_BENCH_CHECKPOINT_S";
/// Default checkpoint interval, s.
pub const DEFAULT_INTERVAL_S: f64 = 600.0;
/// First bytes of a checkpoint file.
pub const MAGIC: &[u8; 8] = b"ECAPCKPT";
/// Version of the file layout; bump it when [`Head`] or a solver state changes shape (a
/// change of solver source changes the key anyway).
pub const LAYOUT: u32 = 1;

/// What a checkpoint says about itself, ahead of the state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Head {
    /// [`LAYOUT`] when written.
    pub layout: u32,
    /// The cache key of the run.
    pub key: String,
    /// The method.
    pub method: Method,
    /// The solver revision that wrote it.
    pub revision: String,
}

impl Head {
    /// Whether this binary's solver revision wrote it (same layout and revision).
    pub fn current(&self) -> bool {
        self.layout == LAYOUT && self.revision == revision(self.method)
    }
}

/// A solver state a checkpoint can hold.
pub trait Resumable: Serialize + DeserializeOwned + Sync {
    /// Piston travel reached, mm.
    fn stroke_mm(&self) -> f64;
}

impl Resumable for ecap_sph::SphState {
    fn stroke_mm(&self) -> f64 {
        ecap_sph::SphState::stroke_mm(self)
    }
}

impl Resumable for ecap_fem::FemState {
    fn stroke_mm(&self) -> f64 {
        ecap_fem::FemState::stroke_mm(self)
    }
}

/// The checkpoint interval from [`INTERVAL_ENV`] (`None`: only on a signal).
pub fn interval() -> Result<Option<Duration>, CaseError> {
    let s = match std::env::var(INTERVAL_ENV) {
        Ok(s) => s,
        Err(_) => return Ok(Some(Duration::from_secs_f64(DEFAULT_INTERVAL_S))),
    };
    match s.trim().parse::<f64>() {
        Ok(0.0) => Ok(None),
        Ok(v) if v > 0.0 && v.is_finite() => Ok(Some(Duration::from_secs_f64(v))),
        _ => Err(CaseError::Invalid {
            path: format!("${INTERVAL_ENV}"),
            field: INTERVAL_ENV.into(),
            reason: format!("must be a number of seconds >= 0, got `{s}`"),
        }),
    }
}

/// The checkpoint file of `key` in the cache folder `dir`.
pub fn path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("{key}.ckpt"))
}

/// The file's bytes for `state` of the run `key`.
pub fn encode<S: Serialize>(key: &str, method: Method, state: &S) -> Result<Vec<u8>> {
    let head = Head { layout: LAYOUT, key: key.into(), method, revision: revision(method).into() };
    let mut body = postcard::to_stdvec(&head).context("encoding the checkpoint head")?;
    body.extend(postcard::to_stdvec(state).context("encoding the solver state")?);
    let mut out = Vec::with_capacity(MAGIC.len() + 32 + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&Sha256::digest(&body));
    out.extend(body);
    Ok(out)
}

/// The head and the rest of the body of a checkpoint file, its digest checked.
fn open(bytes: &[u8]) -> Result<(Head, &[u8]), String> {
    let n = MAGIC.len() + 32;
    if bytes.len() < n || &bytes[..MAGIC.len()] != MAGIC {
        let magic = String::from_utf8_lossy(MAGIC);
        return Err(format!("not a checkpoint ({} bytes, no {magic} header)", bytes.len()));
    }
    let body = &bytes[n..];
    if Sha256::digest(body).as_slice() != &bytes[MAGIC.len()..n] {
        return Err("the digest does not match its contents (truncated or damaged)".into());
    }
    let (head, rest) =
        postcard::take_from_bytes::<Head>(body).map_err(|e| format!("unreadable head: {e}"))?;
    Ok((head, rest))
}

/// The state of the run `key` from a checkpoint file's bytes, or why it is not trusted.
pub fn decode<S: DeserializeOwned>(bytes: &[u8], key: &str, method: Method) -> Result<S, String> {
    let (head, rest) = open(bytes)?;
    let want = Head { layout: LAYOUT, key: key.into(), method, revision: revision(method).into() };
    if head != want {
        return Err(format!(
            "written for key {} ({}, layout {}, revision {}), expected key {key} ({method}, layout {LAYOUT}, revision {})",
            head.key, head.method, head.layout, head.revision, want.revision
        ));
    }
    postcard::from_bytes(rest).map_err(|e| format!("unreadable state: {e}"))
}

/// What [`load`] found.
pub enum Found<S> {
    /// A checkpoint of this run.
    State(Box<S>),
    /// None.
    Missing,
    /// A file that cannot be trusted, and why.
    Corrupt(String),
}

/// Reads the checkpoint of `key` in `dir`.
pub fn load<S: DeserializeOwned>(dir: &Path, key: &str, method: Method) -> Found<S> {
    let p = path(dir, key);
    match std::fs::read(&p) {
        Ok(bytes) => match decode(&bytes, key, method) {
            Ok(s) => Found::State(Box::new(s)),
            Err(why) => Found::Corrupt(format!("{}: {why}", p.display())),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Found::Missing,
        Err(e) => Found::Corrupt(format!("{}: {e}", p.display())),
    }
}

/// Writes the checkpoint of `key` in `dir` atomically; returns its size in bytes.
pub fn save<S: Serialize>(dir: &Path, key: &str, method: Method, state: &S) -> Result<usize> {
    let bytes = encode(key, method, state)?;
    let p = path(dir, key);
    ecap_scene::io::write_atomic(&p, &bytes).with_context(|| format!("writing {}", p.display()))?;
    Ok(bytes.len())
}

/// Removes the checkpoint of `key` in `dir`, if any.
pub fn remove(dir: &Path, key: &str) -> Result<()> {
    let p = path(dir, key);
    match std::fs::remove_file(&p) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("removing {}", p.display()))
        }
        _ => Ok(()),
    }
}

/// A checkpoint file's head and the stroke its state reached, for `cache list` (the
/// digest is checked; the revision is not, so a stale checkpoint still describes itself).
pub fn inspect(p: &Path) -> Result<(Head, f64), String> {
    let bytes = std::fs::read(p).map_err(|e| e.to_string())?;
    let (head, rest) = open(&bytes)?;
    let stroke = match head.method {
        Method::Sph => postcard::from_bytes::<ecap_sph::SphState>(rest).map(|s| Resumable::stroke_mm(&s)),
        Method::Fem => postcard::from_bytes::<ecap_fem::FemState>(rest).map(|s| Resumable::stroke_mm(&s)),
    };
    Ok((head, stroke.map_err(|e| format!("unreadable state: {e}"))?))
}

/// Whether the checkpoint file at `p` was written by this binary's solver revision (an
/// unreadable one is not).
pub fn current(p: &Path) -> bool {
    std::fs::read(p).ok().is_some_and(|b| open(&b).is_ok_and(|(h, _)| h.current()))
}

/// A run stopped by a signal: its checkpoint resumes it (exit [`EXIT_STOPPED`]).
#[derive(Debug, thiserror::Error)]
#[error("{method} run stopped by a signal at {stroke_mm:.2} mm of stroke; {saved}")]
pub struct Stopped {
    /// The method.
    pub method: Method,
    /// Stroke reached, mm.
    pub stroke_mm: f64,
    /// Where the checkpoint went, or why it did not.
    pub saved: String,
}

/// The process-wide stop flag, set by SIGTERM and SIGINT once the handlers are installed
/// (by the first call); a second signal ends the process at once (exit 128 + signal).
pub fn stop_flag() -> Result<Arc<AtomicBool>> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    if let Some(f) = FLAG.get() {
        return Ok(f.clone());
    }
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, flag.clone())
            .context("installing the signal handlers")?;
        signal_hook::flag::register(sig, flag.clone()).context("installing the signal handlers")?;
    }
    Ok(FLAG.get_or_init(|| flag).clone())
}

/// The [`Control`] of a cached run: checkpoints every `interval` and stops when `stop` is set.
pub struct Checkpointer {
    dir: PathBuf,
    key: String,
    method: Method,
    interval: Option<Duration>,
    stop: Arc<AtomicBool>,
    last: Mutex<Instant>,
    /// The outcome of the latest save: bytes written and seconds taken, or the error.
    saved: Mutex<Option<Result<(usize, f64), String>>>,
    stroke_mm: Mutex<f64>,
}

impl Checkpointer {
    /// Checkpoints of the run `key` into `dir`.
    pub fn new(
        dir: &Path,
        key: &str,
        method: Method,
        interval: Option<Duration>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        Checkpointer {
            dir: dir.into(),
            key: key.into(),
            method,
            interval,
            stop,
            last: Mutex::new(Instant::now()),
            saved: Mutex::new(None),
            stroke_mm: Mutex::new(0.0),
        }
    }

    /// The latest save's bytes and seconds, or its error (`None`: nothing saved yet).
    pub fn last_save(&self) -> Option<Result<(usize, f64), String>> {
        self.saved.lock().expect("checkpoint lock").clone()
    }

    /// The [`Stopped`] error of this run.
    pub fn stopped(&self) -> Stopped {
        let saved = match self.last_save() {
            Some(Ok(_)) => format!(
                "its checkpoint {} resumes it: run the same command again",
                path(&self.dir, &self.key).display()
            ),
            Some(Err(e)) => format!("its checkpoint could not be written ({e}): it will start afresh"),
            None => "nothing to checkpoint yet".into(),
        };
        Stopped { method: self.method, stroke_mm: *self.stroke_mm.lock().expect("checkpoint lock"), saved }
    }
}

impl<S: Resumable> Control<S> for Checkpointer {
    fn poll(&self) -> Directive {
        if self.stop.load(Ordering::Relaxed) {
            return Directive::Stop;
        }
        match self.interval {
            Some(i) if self.last.lock().expect("checkpoint lock").elapsed() >= i => Directive::Checkpoint,
            _ => Directive::Continue,
        }
    }

    fn checkpoint(&self, state: &S) {
        let t = Instant::now();
        let out = save(&self.dir, &self.key, self.method, state).map_err(|e| format!("{e:#}"));
        if let Err(e) = &out {
            eprintln!("{}: checkpoint not written: {e}", self.method);
        }
        *self.saved.lock().expect("checkpoint lock") = Some(out.map(|b| (b, t.elapsed().as_secs_f64())));
        *self.stroke_mm.lock().expect("checkpoint lock") = state.stroke_mm();
        *self.last.lock().expect("checkpoint lock") = Instant::now();
    }
}
