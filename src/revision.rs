//! Solver revisions: a SHA-256 over the source of the crates that decide a method's results.
//!
//! Compiled twice: by `build.rs`, which bakes the revisions into the binary, and into the
//! library, so tests can recompute them over a copy of the tree.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The crates whose source decides an SPH result (paths from the workspace root).
pub const SPH_SOURCES: &[&str] = &["scene", "sph"];
/// The crates whose source decides an FEM result.
pub const FEM_SOURCES: &[&str] = &["scene", "fem"];

/// Each crate's `Cargo.toml` and every file under its `src/`, sorted by path.
pub fn source_files(root: &Path, crates: &[&str]) -> std::io::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for c in crates {
        files.push(Path::new(c).join("Cargo.toml"));
        let mut stack = vec![Path::new(c).join("src")];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(root.join(&dir))? {
                let entry = entry?;
                let rel = dir.join(entry.file_name());
                if entry.file_type()?.is_dir() {
                    stack.push(rel);
                } else {
                    files.push(rel);
                }
            }
        }
    }
    files.sort();
    Ok(files)
}

/// Hex SHA-256 over [`source_files`]: each file's relative path, its length and its bytes.
pub fn source_revision(root: &Path, crates: &[&str]) -> std::io::Result<String> {
    let mut h = Sha256::new();
    for rel in source_files(root, crates)? {
        let bytes = std::fs::read(root.join(&rel))?;
        h.update(rel.to_string_lossy().replace('\\', "/").as_bytes());
        h.update([0]);
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(hex(&h.finalize()))
}

/// Lower-case hexadecimal of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
