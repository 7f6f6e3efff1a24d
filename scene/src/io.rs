//! Atomic output: write to a temporary file beside the target, then rename, so an
//! interrupted run never leaves a truncated report or summary.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A temporary path beside `path` that keeps its extension (plotters picks the image
/// format from it): `dir/.name.tmp-<pid>.ext`.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}{ext}", std::process::id()))
}

/// Runs `write` on a temporary path beside `path` (its folder created if needed), then
/// renames the file into place; on error the temporary file is removed.
pub fn write_atomic_with<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = temp_path(path);
    let out = write(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(E::from));
    if out.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    out
}

/// Writes `bytes` to `path` atomically (temp file in the same folder, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |tmp| {
        let mut f = std::fs::File::create(tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })
}
