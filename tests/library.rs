//! The library as a Rust user drives it: typed reports and the bench engine
//! (discovery, the runner, resume, shards, merge and the table), with no
//! command line.

use std::path::PathBuf;

use phpush::backend::{BackendChoice, select};
use phpush::bench::{
    BenchSettings, Progress, Quiet, Shard, discover, merge, read_valid, run, summarise,
};
use phpush::execute::TrialSettings;
use phpush::planner::{PlanSettings, planner_by_name};
use phpush::report::{ActionReport, Context, RunSettings, SolveReport, solve};
use phpush::sim::{EvaluatorChoice, PhysicsParams};
use phpush::uncertainty::Uncertainty;

fn settings(planners: &[&str]) -> BenchSettings {
    BenchSettings {
        planners: planners.iter().map(|s| s.to_string()).collect(),
        jobs: 2,
        ..BenchSettings::default()
    }
}

fn scenes() -> Vec<phpush::bench::SceneEntry> {
    discover(&[PathBuf::from("scenes/fig1"), PathBuf::from("scenes/simple")]).unwrap()
}

fn cpu() -> phpush::backend::Backend {
    select(BackendChoice::Cpu, PhysicsParams::default()).unwrap()
}

#[test]
fn a_report_survives_its_json_and_its_fields_are_typed() {
    let scene = phpush::scene::load_scene("scenes/fig1/fig1.json".as_ref()).unwrap();
    let backend = cpu();
    let noise = Uncertainty::new(0.005, 0.005).unwrap();
    let run = RunSettings::new(
        PlanSettings::default(),
        TrialSettings {
            trials: 3,
            noise,
            ..TrialSettings::default()
        },
        false,
        EvaluatorChoice::ThreeD,
    );
    let ctx = Context {
        sim: backend.sim.as_ref(),
        info: &backend.info,
        run: &run,
        record: None,
    };
    let planner = planner_by_name("phia+").unwrap();
    let r = solve(&scene, "scenes/fig1/fig1.json", planner.as_ref(), &ctx).unwrap();
    assert!(!r.actions.is_empty(), "phia+ pushes on fig1");
    assert_eq!(r.scene_hash, scene.content_hash());
    assert_eq!(r.evaluator, "3d");
    assert_eq!(r.success, r.verdicts.three_d.success);
    let t = r.trials.as_ref().expect("noise runs trials");
    assert_eq!(t.trials, 3);
    assert_eq!(t.success_rate, t.successes as f64 / 3.0);
    // The planner planned against the trials' noise.
    assert_eq!(run.plan.uncertainty, noise);
    let back: SolveReport = serde_json::from_str(&r.to_json()).unwrap();
    assert_eq!(back, r);
    // The trial fields sit at the top level, as docs/results.md lists them.
    let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    assert_eq!(v["trials"], 3);
    assert!(v["success_rate"].is_number());
    assert!(v.get("folder").is_none(), "solve reports have no folder");
    // Each action turns back into the push it reports.
    for a in &r.actions {
        let again = ActionReport::new(&a.action(), None, None);
        assert_eq!(
            (again.waypoints.clone(), again.heading, again.primitive),
            (a.waypoints.clone(), a.heading, a.primitive)
        );
    }
}

#[derive(Default)]
struct Counting {
    started: std::sync::Mutex<Option<(usize, usize)>>,
    finished: std::sync::atomic::AtomicUsize,
}

impl Progress for Counting {
    fn start(&self, pairs: usize, done: usize) {
        *self.started.lock().unwrap() = Some((pairs, done));
    }
    fn finished(&self, _: &SolveReport) {
        self.finished
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

#[test]
fn the_bench_engine_runs_resumes_and_merges_shards_from_rust() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = scenes();
    assert_eq!(scenes.len(), 11);
    assert!(scenes.iter().any(|s| s.folder == "simple"));
    let backend = cpu();
    let s = settings(&["phia", "ooa"]);
    let full = dir.path().join("full.jsonl");
    let progress = Counting::default();
    let done = run(&scenes, &backend, &full, &s, &progress).unwrap();
    assert_eq!(done.ran, 22);
    assert_eq!(*progress.started.lock().unwrap(), Some((22, 0)));
    assert_eq!(
        progress.finished.load(std::sync::atomic::Ordering::Relaxed),
        22
    );
    // The file holds what the run returned, in its fixed order.
    let on_disk = read_valid(&full).unwrap();
    assert!(on_disk.unreadable.is_empty());
    assert_eq!(on_disk.lines, done.lines);
    assert_eq!(done.lines[0].planner, "phia");
    assert_eq!(done.lines[1].planner, "ooa");

    // A resume with the same settings has nothing left to run.
    let again = run(
        &scenes,
        &backend,
        &full,
        &BenchSettings {
            resume: true,
            ..s.clone()
        },
        &Quiet,
    )
    .unwrap();
    assert_eq!((again.ran, again.resumed), (0, 22));

    // Two shards, merged, are the whole run.
    let mut parts = Vec::new();
    for k in 1..=2 {
        let p = dir.path().join(format!("shard{k}.jsonl"));
        let shard = Some(Shard { k, n: 2 });
        let d = run(
            &scenes,
            &backend,
            &p,
            &BenchSettings { shard, ..s.clone() },
            &Quiet,
        )
        .unwrap();
        assert_eq!(d.ran, 11);
        assert!(d.lines.iter().all(|l| l.shard == Some(format!("{k}/2"))));
        parts.push(p);
    }
    let m = merge(&parts, false).unwrap();
    assert!(m.missing_shards.is_empty());
    assert_eq!(m.duplicates, 0);
    let strip = |l: &SolveReport| {
        (
            l.scene.clone(),
            l.planner.clone(),
            l.success,
            l.actions.len(),
        )
    };
    let mut a: Vec<_> = m.lines.iter().map(strip).collect();
    let mut b: Vec<_> = done.lines.iter().map(strip).collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
    assert!(m.lines.iter().all(|l| l.shard.is_none()));
    // One shard alone is named as missing its partner.
    let half = merge(&parts[..1], false).unwrap();
    assert_eq!(half.missing_shards, vec!["2/2".to_string()]);

    // The table from the typed lines: one row per folder and planner.
    let rows = summarise(&done.lines, &s.planners);
    assert_eq!(rows.len(), 4);
    let fig1 = rows
        .iter()
        .find(|r| r.folder == "fig1" && r.planner == "ooa")
        .unwrap();
    assert_eq!(fig1.scenes, 1);
    let simple_ok = done
        .lines
        .iter()
        .filter(|l| l.folder.as_deref() == Some("simple") && l.planner == "phia" && l.success)
        .count();
    let row = rows
        .iter()
        .find(|r| r.folder == "simple" && r.planner == "phia")
        .unwrap();
    assert_eq!(row.success_rate, simple_ok as f64 / 10.0);
}

#[test]
fn a_run_with_other_settings_does_not_resume_and_keeps_a_copy() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = &scenes()[..1];
    let backend = cpu();
    let out = dir.path().join("r.jsonl");
    run(scenes, &backend, &out, &settings(&["ooa"]), &Quiet).unwrap();
    let mut other = settings(&["ooa"]);
    other.resume = true;
    other.levels[0].plan.seed = 9;
    let d = run(scenes, &backend, &out, &other, &Quiet).unwrap();
    assert_eq!((d.ran, d.resumed), (1, 0));
    let backups = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".bak"))
        })
        .count();
    assert_eq!(backups, 1, "the other run's lines were copied aside");
}

#[test]
fn discovery_without_scenes_is_an_error_naming_the_paths() {
    let dir = tempfile::tempdir().unwrap();
    let e = discover(&[dir.path().to_path_buf()]).unwrap_err();
    assert!(e.to_string().contains("no scene files"), "{e}");
}
