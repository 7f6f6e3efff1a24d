//! `ecap-bench cache list|prune`: the run cache's entries, and removing the stale ones.

use anyhow::Result;

/// Prints key, case, method, resolution, status, wall time and size of every entry, then the
/// checkpoints of unfinished runs with the stroke each reached.
pub fn list() -> Result<()> {
    let dir = crate::cache::default_dir();
    let entries = crate::cache::list(&dir)?;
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
    let checkpoints = crate::cache::checkpoints(&dir);
    if !checkpoints.is_empty() {
        println!("checkpoints of unfinished runs ({}; the same run resumes from its own)", checkpoints.len());
        println!("{:<32} {:<6} {:>10} {:>9} current", "key", "method", "stroke_mm", "size_kB");
    }
    for (path, bytes) in &checkpoints {
        match crate::checkpoint::inspect(path) {
            Ok((head, stroke)) => println!(
                "{:<32} {:<6} {:>10.3} {:>9.0} {}",
                head.key,
                head.method.name(),
                stroke,
                *bytes as f64 / 1024.0,
                if head.current() { "yes" } else { "no (stale source)" }
            ),
            Err(why) => println!("{}: unreadable ({why})", path.display()),
        }
    }
    Ok(())
}

/// Removes the entries no current solver source can produce and prints them.
pub fn prune() -> Result<()> {
    let dir = crate::cache::default_dir();
    let removed = crate::cache::prune(&dir)?;
    for p in &removed {
        println!("removed {}", p.display());
    }
    println!("pruned {} entries from {}", removed.len(), dir.display());
    Ok(())
}
