//! Atomic file writes: write a temporary file in the target's folder, then rename, so an
//! interrupted run never leaves a half-written file under the final name.

use crate::error::CompareError;
use std::path::{Path, PathBuf};

/// A temporary path beside `path` that keeps its extension (plotters picks the image
/// format from it): `dir/.name.tmp-<pid>.ext`.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}{ext}", std::process::id()))
}

/// Renames `tmp` over `path`.
pub fn commit(tmp: &Path, path: &Path) -> Result<(), CompareError> {
    std::fs::rename(tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        CompareError::io(path, e)
    })
}

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), CompareError> {
    let tmp = temp_path(path);
    std::fs::write(&tmp, bytes).map_err(|e| CompareError::io(&tmp, e))?;
    commit(&tmp, path)
}

/// Runs `f` on a temporary path beside `path`, then renames it into place; on error the
/// temporary file is removed.
pub fn write_with<F>(path: &Path, f: F) -> Result<(), CompareError>
where
    F: FnOnce(&Path) -> Result<(), CompareError>,
{
    let tmp = temp_path(path);
    match f(&tmp) {
        Ok(()) => commit(&tmp, path),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
