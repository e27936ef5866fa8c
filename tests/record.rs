//! Rerun recordings of the 3D episodes (`solve --record`, `bench
//! --record`; the `rerun` feature), read back with `rerun rrd print`, the
//! Rerun package's own reader. Skips with a reason where no `rerun` is on
//! PATH, except under PHPUSH_REQUIRE_RERUN=1 (`.ci/run`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use phpush::execute::{EpisodeObserver, ExecuteParams, Execution, execute_observed};
use phpush::planner::Action;
use phpush::report::SolveReport;
use phpush::scene::{Config, load_scene};
use phpush::sim::{Evaluator, Frame3, Outcome, PhysicsParams, Rapier3dSim};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `rerun`, if installed.
fn rerun() -> Option<&'static str> {
    let ok = Command::new("rerun")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    match ok {
        true => Some("rerun"),
        false if std::env::var("PHPUSH_REQUIRE_RERUN").as_deref() == Ok("1") => {
            panic!("PHPUSH_REQUIRE_RERUN=1 but no rerun on PATH (pip install rerun-sdk)")
        }
        false => {
            eprintln!("skipped: no rerun on PATH (pip install rerun-sdk)");
            None
        }
    }
}

/// Rows logged per entity of a recording, as `rerun rrd print` lists its
/// chunks.
fn rows(bin: &str, file: &Path) -> BTreeMap<String, usize> {
    let out = Command::new(bin)
        .args(["rrd", "print"])
        .arg(file)
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut rows = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        // Chunk(…) with N rows (…) - /entity - data columns: […]
        let Some((_, rest)) = line.split_once(" with ") else {
            continue;
        };
        let n: usize = rest.split(' ').next().unwrap().parse().unwrap();
        let entity = rest.split(" - ").nth(1).unwrap().to_string();
        *rows.entry(entity).or_insert(0) += n;
    }
    rows
}

/// Counts the frames an episode hands its observer.
#[derive(Default)]
struct Count(usize);

impl EpisodeObserver for &mut Count {
    fn action(&mut self, _: usize, _: &Action, _: &Config) {}
    fn frame(&mut self, _: &Frame3) {
        self.0 += 1;
    }
    fn outcome(&mut self, _: &Outcome) {}
    fn finished(&mut self, _: &Execution) {}
}

#[test]
fn a_solve_records_its_nominal_episode_and_each_trial() {
    let d = dir("record-solve");
    let file = d.join("s1.rrd");
    let out = Command::new(env!("CARGO_BIN_EXE_phpush"))
        .args([
            "solve",
            "scenes/papallas/s1.json",
            "--planner",
            "phia+",
            "--backend",
            "cpu",
        ])
        .args([
            "--trials",
            "2",
            "--pose-noise",
            "0.005",
            "--json",
            "--record",
        ])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: SolveReport = serde_json::from_slice(&out.stdout).unwrap();
    for f in ["s1.rrd", "s1.trial-1.rrd", "s1.trial-2.rrd"] {
        assert!(d.join(f).is_file(), "{f} was not written");
    }
    let Some(bin) = rerun() else { return };
    // Rerun's own check that its viewer can load every recording.
    let verify = Command::new(bin)
        .args(["rrd", "verify"])
        .args(["s1.rrd", "s1.trial-1.rrd", "s1.trial-2.rrd"].map(|f| d.join(f)))
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stderr)
    );
    let got = rows(bin, &file);
    for e in [
        "/world/shelf",
        "/world/cylinders",
        "/world/arm",
        "/world/path_region",
        "/world/plan",
        "/world/log",
    ] {
        assert!(got.contains_key(e), "{e} missing from {got:?}");
    }
    // As many cylinder frames as the evaluator hands out replaying the plan.
    let scene = load_scene(Path::new("scenes/papallas/s1.json")).unwrap();
    let actions: Vec<Action> = report.actions.iter().map(|a| a.action()).collect();
    let sim = Rapier3dSim::new(PhysicsParams::default());
    let mut count = Count::default();
    let p = ExecuteParams::default();
    let e = execute_observed(
        &scene,
        &actions,
        &sim as &dyn Evaluator,
        &p,
        Some(Box::new(&mut count)),
    );
    assert_eq!(e.success, report.verdicts.three_d.success);
    assert!(count.0 > 10);
    assert_eq!(got["/world/cylinders"], count.0);
    assert_eq!(got["/world/arm"], count.0);
    // One path region and one path per action.
    assert_eq!(got["/world/plan"], actions.len());
}

#[test]
fn a_bench_records_a_file_per_pair_and_a_bad_target_is_refused() {
    let d = dir("record-bench");
    let rec = d.join("rec");
    let out = Command::new(env!("CARGO_BIN_EXE_phpush"))
        .args([
            "bench",
            "scenes/fig1",
            "scenes/simple",
            "--planners",
            "phia+,ooa",
            "--backend",
            "cpu",
        ])
        .arg("--out")
        .arg(d.join("r.jsonl"))
        .arg("--record")
        .arg(&rec)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(rec.join("fig1/fig1.phia+.rrd").is_file());
    assert!(rec.join("simple/simple-001.ooa.rrd").is_file());
    let n = std::fs::read_dir(rec.join("simple")).unwrap().count();
    assert_eq!(n, 20);
    for (target, why) in [
        ("no/such/ep.rrd", "does not exist"),
        ("ep.txt", "ends in .rrd"),
    ] {
        let bad = Command::new(env!("CARGO_BIN_EXE_phpush"))
            .args(["solve", "scenes/fig1/fig1.json", "--record"])
            .arg(d.join(target))
            .output()
            .unwrap();
        assert_eq!(bad.status.code(), Some(2), "{target}");
        assert!(
            String::from_utf8_lossy(&bad.stderr).contains(why),
            "{target}"
        );
    }
}
