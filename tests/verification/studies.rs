//! The studies of issue 6 on a shortened case (12 mm stroke, 2.0 and 1.5 mm rungs), so
//! the whole pipeline runs in the test suite: every chart and table, checked data.

use ecap_bench::studies::stability::report::write_stability;
use ecap_bench::studies::stability::stability;
use ecap_bench::studies::sweep::report::write_sweep;
use ecap_bench::studies::sweep::sweep;
use ecap_scene::{Case, Method, Status};

fn short_case() -> Case {
    let text = include_str!("../../cases/fagan2012-psi45.toml")
        .replace("name = \"fagan2012-psi45\"", "name = \"studies-test\"")
        .replace("stroke_mm = 40.0", "stroke_mm = 12.0")
        .replace(
            "coarse = { sph_spacing_mm = 0.625, fem_element_mm = 0.625 }",
            "coarse = { sph_spacing_mm = 1.5, fem_element_mm = 1.5 }",
        );
    Case::parse(&text, "studies-test").expect("valid shortened case")
}

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_two_rung_sweep_writes_every_chart_and_consistent_data() {
    let case = short_case();
    let dir = out_dir("sweep");
    let ladders = vec![(Method::Sph, vec![2.0, 1.5]), (Method::Fem, vec![2.0, 1.5])];
    let (s, _) = sweep(&case, &ladders, &dir.join("cache"), 1, 2, true).unwrap();
    write_sweep(&s, &dir).unwrap();
    for f in ["table.md", "table.csv", "sweep.json"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    for (key, _) in ecap_bench::studies::sweep::HEADLINE_METRICS {
        let png = dir.join(format!("error_vs_cost_{key}.png"));
        assert!(
            std::fs::metadata(&png).map(|m| m.len() > 10_000).unwrap_or(false),
            "{png:?} missing or empty"
        );
    }
    for m in [Method::Sph, Method::Fem] {
        let rungs: Vec<_> = s.rungs.iter().filter(|r| r.method == m).collect();
        assert_eq!(rungs.len(), 2);
        assert!(rungs.iter().all(|r| r.run.status == Status::Completed), "{m}: {:?}", rungs[0].run.reason);
        let (coarse, fine) = (rungs[0], rungs[1]);
        // Cost rises with resolution: more points and more steps (SPH) or Newton iterations (FEM).
        assert!(fine.run.points > coarse.run.points);
        assert!(fine.run.steps + fine.run.iterations > coarse.run.steps + coarse.run.iterations);
        // The finest run has zero self-error; the other's errors are finite.
        assert_eq!(fine.metrics.field_l2_vs_finest, Some(0.0));
        for e in fine.error_vs_finest.values() {
            assert_eq!(*e, 0.0);
        }
        assert!(!coarse.error_vs_finest.is_empty());
        for e in coarse.error_vs_finest.values().chain(coarse.error_vs_reference.values()) {
            assert!(e.is_finite() && *e >= 0.0);
        }
        assert!(coarse.metrics.field_l2_vs_finest.is_some_and(|e| e > 0.0 && e < 1.0));
    }
}

#[test]
fn stability_matrix_fails_sph_at_cfl_x4_and_completes_the_baseline() {
    let case = short_case();
    let dir = out_dir("stability");
    let rows = stability(&case, &dir.join("cache"), 2, 2, true).unwrap();
    write_stability(&case.file.name, &rows, &dir).unwrap();
    assert!(std::fs::metadata(dir.join("stability.png")).map(|m| m.len() > 10_000).unwrap_or(false));
    assert!(dir.join("table.md").is_file() && dir.join("stability.csv").is_file());
    let row =
        |name: &str| rows.iter().find(|r| r.variant.name == name).unwrap_or_else(|| panic!("no {name}"));
    let cfl4 = row("sph-cfl-x4");
    assert_eq!(cfl4.run.status, Status::Failed, "CFL x4 must not complete");
    assert!(cfl4.stroke_fraction < 1.0);
    let reason = cfl4.run.reason.to_lowercase();
    assert!(!reason.starts_with("rejected"), "CFL x4 must run and go unstable, not be refused: {reason}");
    assert!(
        ["nan", "unstable", "escap", "outside the die", "kinetic", "blow"].iter().any(|w| reason.contains(w)),
        "CFL x4 must fail by an instability, not `{}`",
        cfl4.run.reason
    );
    for name in ["sph-baseline", "fem-baseline"] {
        let r = row(name);
        assert_eq!(r.run.status, Status::Completed, "{name}: {}", r.run.reason);
        assert_eq!(r.tip_error_vs_baseline, Some(0.0));
    }
}

/// Issue 14: a study as a plan. Every line runs into the cache with `run-plan`, after which
/// nothing is missing and the cached runs are bitwise the runs (JSON round trip included).
#[test]
fn issue14_plan_lines_run_into_the_cache_and_nothing_is_missing() {
    use ecap_bench::studies::plan::{Needed, missing, read_plan, run_line, write_plan};
    let case = short_case();
    let dir = out_dir("plan");
    let cache = dir.join("cache");
    let needed: Vec<Needed> = [2.0, 1.5]
        .iter()
        .map(|&h| Needed { case: case.clone(), method: Method::Fem, resolution_mm: h })
        .collect();
    let written = write_plan(&dir.join("plan.jsonl"), &needed).unwrap();
    let lines = read_plan(&dir.join("plan.jsonl")).unwrap();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[1].key, written[1].key);
    assert_eq!(missing(&needed, &cache).unwrap().len(), 2);
    let first = run_line(&lines[0], &cache, true).unwrap();
    assert_eq!(missing(&needed, &cache).unwrap().len(), 1);
    run_line(&lines[1], &cache, true).unwrap();
    assert!(missing(&needed, &cache).unwrap().is_empty());
    match ecap_bench::cache::load(&cache, &lines[0].key) {
        ecap_bench::cache::Lookup::Hit(r) => assert!(*r == first, "the cached run is bitwise the run"),
        _ => panic!("line 0 is cached"),
    }
    let mut stale = lines[0].clone();
    stale.key = "0".repeat(32);
    assert!(run_line(&stale, &cache, true).is_err(), "a plan from another solver revision is refused");
}

/// Issue 14: a `run-plan` task killed mid-run leaves nothing a later render trusts: the run
/// is still missing, and no entry exists under its key.
#[test]
fn issue14_a_killed_run_plan_task_leaves_no_trusted_entry() {
    use ecap_bench::studies::plan::{Needed, missing, write_plan};
    let case = short_case();
    let dir = out_dir("killed");
    let cache = dir.join("cache");
    let needed = vec![Needed { case, method: Method::Sph, resolution_mm: 1.0 }];
    let lines = write_plan(&dir.join("plan.jsonl"), &needed).unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ecap-bench"))
        .args([
            "run-plan",
            dir.join("plan.jsonl").to_str().unwrap(),
            "--index",
            "0",
            "--quiet",
            "--threads",
            "1",
        ])
        .env("ECAP_BENCH_CACHE", &cache)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "the SPH run takes longer than 1.5 s");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!ecap_bench::cache::entry_path(&cache, &lines[0].key).exists());
    assert_eq!(missing(&needed, &cache).unwrap().len(), 1);
}
