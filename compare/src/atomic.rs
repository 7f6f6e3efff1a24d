//! Atomic file writes (the shared `ecap_scene::io`), with this crate's error type.

use crate::error::CompareError;
use std::path::Path;

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), CompareError> {
    ecap_scene::io::write_atomic(path, bytes).map_err(|e| CompareError::io(path, e))
}

/// Runs `f` on a temporary path beside `path`, then renames it into place; on error the
/// temporary file is removed.
pub fn write_with<F>(path: &Path, f: F) -> Result<(), CompareError>
where
    F: FnOnce(&Path) -> Result<(), CompareError>,
{
    ecap_scene::io::write_atomic_with(path, |tmp| f(tmp).map_err(Wrapped::Compare)).map_err(|e| match e {
        Wrapped::Compare(e) => e,
        Wrapped::Io(e) => CompareError::io(path, e),
    })
}

/// A compare error or the rename's I/O error.
enum Wrapped {
    Compare(CompareError),
    Io(std::io::Error),
}

impl From<std::io::Error> for Wrapped {
    fn from(e: std::io::Error) -> Self {
        Wrapped::Io(e)
    }
}
