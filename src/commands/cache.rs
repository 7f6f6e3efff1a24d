//! `ecap-bench cache list|prune|adopt`: the run cache's entries, removing the stale ones, and
//! adopting those of an earlier revision that this binary reproduces.

use anyhow::Result;

/// Prints key, case, method, resolution, status, wall time and size of every entry, then the
/// checkpoints of unfinished runs with the stroke each reached.
pub fn list() -> Result<()> {
    let dir = crate::cache::default_dir();
    let entries = crate::cache::list(&dir)?;
    println!("cache {} ({} entries)", dir.display(), entries.len());
    println!(
        "{:<32} {:<28} {:<6} {:>7} {:<10} {:>9} {:>9} {:<8} current",
        "key", "case", "method", "res_mm", "status", "wall_s", "size_kB", "revision"
    );
    for l in &entries {
        match &l.entry {
            Ok(e) => println!(
                "{:<32} {:<28} {:<6} {:>7} {:<10} {:>9.1} {:>9.0} {:<8} {}",
                e.key,
                e.result.case,
                e.result.method.name(),
                e.result.resolution_mm,
                e.result.status.name(),
                e.result.cost.wall_s,
                l.bytes as f64 / 1024.0,
                &e.revision[..e.revision.len().min(8)],
                match (l.current(), &e.adopted_from) {
                    (true, Some(from)) => format!("yes (adopted from {})", &from[..from.len().min(8)]),
                    (true, None) => "yes".to_string(),
                    (false, _) => "no (stale source)".to_string(),
                }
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

/// Adopts the `method` entries of the earlier revision `from` (a prefix) after re-running the
/// ones that took at most `verify_under_s` seconds and finding them identical
/// ([`crate::adopt`]); prints what was verified, adopted and left.
pub fn adopt(
    method: ecap_scene::Method,
    from: &str,
    verify_under_s: f64,
    threads: Option<usize>,
    quiet: bool,
) -> Result<()> {
    super::set_threads(threads)?;
    let dir = crate::cache::default_dir();
    let a = crate::adopt::adopt(&dir, method, from, verify_under_s, quiet)?;
    println!("{method} revision {} against this binary's {}", a.from, crate::cache::revision(method));
    for (case, h, wall) in &a.verified {
        println!("  verified  {case:<28} {h:>7} mm  identical (re-run in {wall:.1} s)");
    }
    for (case, h, wall) in &a.adopted {
        println!("  adopted   {case:<28} {h:>7} mm  ({wall:.1} s saved)");
    }
    for (case, h, why) in &a.skipped {
        println!("  left      {case:<28} {h:>7} mm  {why}");
    }
    let saved: f64 = a.adopted.iter().map(|x| x.2).sum();
    println!(
        "{} runs re-run identical, {} adopted ({saved:.0} s of solver time kept), {} left",
        a.verified.len(),
        a.adopted.len(),
        a.skipped.len()
    );
    Ok(())
}
