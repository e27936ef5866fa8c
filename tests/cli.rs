//! The real binary: JSON contracts, help text and exit codes.
#![cfg(feature = "cli")]
use crate::common;
use common::phpush;
use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn json(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn h0_json_has_bars_with_null_infinity() {
    let csv = tmp("square.csv");
    std::fs::write(&csv, "x,y\n0,0\n1,0\n# comment\n0,1\n\n1,1\n0,0\n").unwrap();
    let v = json(&phpush(&["h0", "--json", csv.to_str().unwrap()]));
    let bars = v["bars"].as_array().unwrap();
    // Unit square plus a duplicate: three merges at 1, the duplicate's 0-bar dropped.
    assert_eq!(bars.len(), 4);
    for b in &bars[..3] {
        assert_eq!(b[0].as_f64(), Some(0.0));
        assert_eq!(b[1].as_f64(), Some(1.0));
    }
    assert!(bars[3][1].is_null());
}

#[test]
fn inspect_json_follows_the_design_contract() {
    let v = json(&phpush(&["inspect", "--json", "scenes/fig1/fig1.json"]));
    let region = &v["path_region"];
    assert_eq!(region["angle"].as_f64(), Some(0.0));
    let blockers: Vec<u64> = region["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(blockers, vec![0, 1, 2, 3, 4, 5, 6]);
    let deaths = v["h0_deaths"].as_array().unwrap();
    assert_eq!(deaths.len(), blockers.len() - 1);
    let cand = v["candidate_radii"].as_array().unwrap();
    let pushes = v["pushes"].as_array().unwrap();
    assert_eq!(pushes.len(), cand.len());
    for (p, r) in pushes.iter().zip(cand) {
        assert_eq!(&p["radius"], r);
        assert_eq!(p["rect"].as_array().unwrap().len(), 4);
        assert!(["up", "down"].contains(&p["direction"].as_str().unwrap()));
        assert!(
            p["waypoints"]
                .as_array()
                .unwrap()
                .iter()
                .all(|w| w.as_array().unwrap().len() == 2)
        );
        assert!(!p["objects"].as_array().unwrap().is_empty());
    }
}

#[test]
fn inspect_over_a_folder_gives_an_array() {
    let v = json(&phpush(&["inspect", "--json", "scenes/papallas"]));
    assert_eq!(v.as_array().unwrap().len(), 10);
}

#[test]
fn gen_is_reproducible() {
    let (a, b) = (tmp("gen_a"), tmp("gen_b"));
    for d in [&a, &b] {
        let _ = std::fs::remove_dir_all(d);
        let out = phpush(&[
            "gen",
            "--kind",
            "random",
            "--count",
            "3",
            "--seed",
            "9",
            "--out",
            d.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(json(&out)["files"].as_array().unwrap().len(), 3);
    }
    for k in 1..=3 {
        let name = format!("random-{k:03}.json");
        assert_eq!(
            std::fs::read(a.join(&name)).unwrap(),
            std::fs::read(b.join(&name)).unwrap()
        );
    }
}

#[test]
fn gen_knobs_shape_the_scenes_and_gen_never_overwrites_silently() {
    let d = tmp("gen_knobs");
    let _ = std::fs::remove_dir_all(&d);
    let o = d.to_str().unwrap();
    let args = [
        "gen",
        "--kind",
        "random",
        "--count",
        "4",
        "--seed",
        "5",
        "--obstacles",
        "15-25",
        "--shelf",
        "0.7x0.6",
        "--radius",
        "0.025",
        "--out",
        o,
    ];
    let out = phpush(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for k in 1..=4 {
        let path = d.join(format!("random-{k:03}.json"));
        let s = phpush::scene::load_scene(&path).unwrap();
        assert!(
            (15..=25).contains(&s.obstacles.len()),
            "{}",
            s.obstacles.len()
        );
        assert_eq!(
            (s.shelf.depth, s.shelf.width, s.object_radius),
            (0.7, 0.6, 0.025)
        );
        let g = s.generator.unwrap();
        assert!(
            g.contains("--obstacles 15-25") && g.contains("--shelf 0.7x0.6"),
            "{g}"
        );
    }
    let before = std::fs::read(d.join("random-001.json")).unwrap();
    assert_bad(&args, "already exists");
    assert_eq!(std::fs::read(d.join("random-001.json")).unwrap(), before);
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(phpush(&forced).status.success());
    let bad: &[(&[&str], &str)] = &[
        (&["--radius=-0.01"], "radius must be"),
        (&["--shelf", "1xfoo"], "is not DEPTHxWIDTH"),
        (&["--obstacles", "9-3"], "--obstacles 9-3"),
        (&["--obstacles", "5000"], "--obstacles 5000-5000"),
        (&["--shelf", "0.1x0.1"], "too small"),
        (
            &["--count", "0"],
            "--count must be between 1 and 100000, got 0",
        ),
        (
            &["--count", "10000000"],
            "--count must be between 1 and 100000, got 10000000",
        ),
    ];
    for (extra, want) in bad {
        let mut a = vec!["gen", "--kind", "random", "--out", o, "--force"];
        a.extend_from_slice(extra);
        assert_bad(&a, want);
    }
}

#[test]
fn help_is_real_and_exits_zero() {
    for cmd in ["h0", "inspect", "gen"] {
        let out = phpush(&[cmd, "--help"]);
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("--json") && text.len() > 200, "{cmd}: {text}");
    }
}

#[test]
fn solve_and_bench_help_name_every_planner() {
    for cmd in ["solve", "bench"] {
        let out = phpush(&[cmd, "--help"]);
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        // The list is built from the planner table, so a new planner
        // cannot be left out of the help as phim once was.
        let names = phpush::planner::planner_names()
            .collect::<Vec<_>>()
            .join(", ");
        assert!(
            text.contains(&names),
            "{cmd} --help lacks '{names}': {text}"
        );
    }
}

#[test]
fn solve_prints_one_line_with_the_plans_own_odds_beside_the_trials() {
    let mut args = vec![
        "solve",
        "scenes/fig1/fig1.json",
        "--planner",
        "rphis",
        "--backend",
        "cpu",
        "--pose-noise",
        "0.005",
        "--actuation-noise",
        "0.005",
        "--trials",
        "2",
    ];
    let out = phpush(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    args.push("--json");
    let v = json(&phpush(&args));
    let n = v["actions"].as_array().unwrap().len();
    let pushes = if n == 1 {
        "1 push ".to_string()
    } else {
        format!("{n} pushes ")
    };
    let odds = format!(
        "on {:.0}% of its particles",
        100.0 * v["plan_probability"].as_f64().unwrap()
    );
    assert!(text.contains(&pushes) && text.contains(&odds), "{text}");
    assert!(text.contains("of 2 trials under noise"), "{text}");
}

fn assert_bad(args: &[&str], want: &str) {
    let out = phpush(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(want), "{args:?}: wanted '{want}' in '{err}'");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_and_usage_exit_2_with_a_message() {
    let text = tmp("text.csv");
    std::fs::write(&text, "1,2\nhello,3\n").unwrap();
    let cols = tmp("cols.csv");
    std::fs::write(&cols, "1,2\n3,4,5\n").unwrap();
    let bad_scene = tmp("bad.json");
    std::fs::write(&bad_scene, "{\"units\": \"m\"").unwrap();
    assert_bad(
        &["h0", text.to_str().unwrap()],
        "line 2: 'hello' is not a finite number",
    );
    assert_bad(
        &["h0", cols.to_str().unwrap()],
        "line 2: expected 2 columns x,y, found 3",
    );
    assert_bad(&["h0", "no/such/file.csv"], "no/such/file.csv");
    assert_bad(
        &["inspect", bad_scene.to_str().unwrap()],
        "bad.json: invalid JSON",
    );
    assert_bad(&["inspect", "missing.json"], "missing.json: No such file");
    assert_bad(
        &["gen", "--kind", "huge", "--out", "x"],
        "invalid value 'huge'",
    );
    assert_bad(&["frobnicate"], "unrecognized subcommand");
}

#[test]
fn solve_json_follows_the_design_contract() {
    let out = phpush(&[
        "solve",
        "scenes/fig1/fig1.json",
        "--planner",
        "phis+",
        "--backend",
        "cpu",
        "--json",
    ]);
    let v = json(&out);
    assert_eq!(v["planner"], "phis+");
    // Judged by the 3D reference physics, with the 2D verdict beside it.
    assert_eq!(v["evaluator"], "3d");
    for e in ["2d", "3d"] {
        assert!(v["verdicts"][e]["success"].is_boolean(), "{e} verdict");
    }
    assert_eq!(v["verdicts"]["3d"]["success"], v["success"]);
    assert_eq!(v["status"], "solved");
    assert_eq!(v["success"], true);
    for key in ["planning_time_s", "execution_time_s"] {
        assert!(v[key].as_f64().unwrap() > 0.0, "{key}");
    }
    assert!(v["nodes_expanded"].as_u64().unwrap() >= 1);
    assert_eq!(v["backend"]["name"], "cpu");
    assert!(v["backend"]["reason"].as_str().unwrap().contains("cpu"));
    let actions = v["actions"].as_array().unwrap();
    assert!(!actions.is_empty());
    for a in actions {
        for key in [
            "radius",
            "objects",
            "direction",
            "waypoints",
            "jammed",
            "stalled",
        ] {
            assert!(a.get(key).is_some(), "{key}");
        }
        let st = &a["state_after"];
        assert_eq!(st["obstacles"].as_array().unwrap().len(), 11);
        assert_eq!(st["target"].as_array().unwrap().len(), 2);
    }
}

#[test]
fn failed_plan_exits_1_and_bad_planner_exits_2() {
    // A zero time budget can never plan fig1.
    let out = phpush(&[
        "solve",
        "scenes/fig1/fig1.json",
        "--planner",
        "phia",
        "--time-limit",
        "0",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "budget");
    assert_bad(
        &["solve", "scenes/fig1/fig1.json", "--planner", "astar"],
        "unknown planner 'astar'",
    );
    assert_bad(
        &["solve", "scenes/fig1/fig1.json", "--time-limit=-1"],
        "--time-limit must be",
    );
}

fn bench_lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn bench_writes_one_line_per_pair_and_resume_skips_done_pairs() {
    let out = tmp("bench.jsonl");
    let _ = std::fs::remove_file(&out);
    let o = out.to_str().unwrap();
    let args = [
        "bench",
        "scenes/simple",
        "--planners",
        "phia,ooa",
        "--out",
        o,
        "--json",
    ];
    let table = json(&phpush(&args));
    let lines = bench_lines(&out);
    assert_eq!(lines.len(), 20);
    assert!(
        lines
            .iter()
            .all(|l| l["folder"] == "simple" && l["scene"].is_string())
    );
    let rows = table.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["planner"], "phia");
    assert_eq!(rows[0]["scenes"], 10);
    // Cut the file mid-line, as a kill would, and resume: the cut pair is redone.
    let text = std::fs::read_to_string(&out).unwrap();
    let keep: Vec<&str> = text.lines().take(7).collect();
    std::fs::write(
        &out,
        format!(
            "{}\n{}",
            keep.join("\n"),
            &text.lines().nth(7).unwrap()[..40]
        ),
    )
    .unwrap();
    let mut resume = args.to_vec();
    resume.push("--resume");
    let out2 = phpush(&resume);
    assert!(String::from_utf8_lossy(&out2.stderr).contains("13 pairs to run, 7 already"));
    let again = bench_lines(&out);
    assert_eq!(again.len(), 20);
    assert_eq!(common::distinct_pairs(&again), 20);
}

#[test]
fn inspect_covers_every_scene_of_the_suite() {
    let v = json(&phpush(&["inspect", "--json", "scenes"]));
    let docs = v.as_array().unwrap();
    assert_eq!(docs.len(), 171);
    for d in docs {
        let blockers = d["path_region"]["obstacles"].as_array().unwrap().len();
        assert!(d["path_region"]["angle"].as_f64().unwrap().is_finite());
        // Pushes: one per candidate radius, or one for the whole region.
        let want = if blockers == 0 {
            0
        } else {
            d["candidate_radii"].as_array().unwrap().len().max(1)
        };
        assert_eq!(
            d["pushes"].as_array().unwrap().len(),
            want,
            "{}",
            d["scene"]
        );
        assert!(d["h0_deaths"].as_array().unwrap().len() < blockers.max(1));
    }
}

#[test]
fn a_fresh_bench_keeps_earlier_results_aside() {
    let out = tmp("again.jsonl");
    let _ = std::fs::remove_file(&out);
    let o = out.to_str().unwrap();
    let args = [
        "bench",
        "scenes/fig1",
        "--planners",
        "phia",
        "--backend",
        "cpu",
        "--out",
        o,
    ];
    assert!(phpush(&args).status.success());
    let first = std::fs::read_to_string(&out).unwrap();
    let second = phpush(&args);
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(err.contains("kept them as"), "{err}");
    let backup = err
        .split("kept them as ")
        .nth(1)
        .unwrap()
        .split(" (use")
        .next()
        .unwrap();
    assert_eq!(std::fs::read_to_string(backup).unwrap(), first);
    std::fs::remove_file(backup).unwrap();
}

/// The numbers of `bench`'s "wall time:" line on stderr, in order.
fn wall_time_figures(out: &Output) -> Vec<f64> {
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err
        .lines()
        .find(|l| l.contains("wall time:"))
        .unwrap_or_else(|| panic!("no wall time line in {err}"));
    line.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect()
}

#[test]
fn bench_logs_its_progress_where_stderr_is_not_a_terminal() {
    // A log file or CI gets no bar: the run says how far it is in lines,
    // the last when every pair is done.
    let out = tmp("progress.jsonl");
    let _ = std::fs::remove_file(&out);
    let run = phpush(&[
        "bench",
        "scenes/papallas",
        "--planners",
        "phia+",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("10 of 10 pairs done in"), "{err}");
}

#[test]
fn bench_says_where_its_wall_time_went() {
    let out = tmp("stages.jsonl");
    let o = out.to_str().unwrap();
    let cpu = phpush(&[
        "bench",
        "scenes/papallas",
        "--planners",
        "phis",
        "--backend",
        "cpu",
        "--out",
        o,
    ]);
    assert!(cpu.status.success());
    // total = start + lock-step + pairs + table, in seconds.
    let f = wall_time_figures(&cpu);
    assert_eq!(f.len(), 5, "{f:?}");
    assert!((f[1] + f[2] + f[3] + f[4] - f[0]).abs() < 2e-3, "{f:?}");
    assert!(f[3] > 0.0 && f[2] == 0.0, "no lock-step on the CPU: {f:?}");
    if !gpu_there() {
        eprintln!("skipping the GPU half: wgpu finds no adapter");
        return;
    }
    let gpu = phpush(&[
        "bench",
        "scenes/papallas",
        "--planners",
        "phis",
        "--backend",
        "gpu",
        "--out",
        o,
    ]);
    assert!(
        gpu.status.success(),
        "{}",
        String::from_utf8_lossy(&gpu.stderr)
    );
    // A log (stderr is a pipe here) says when each lock-step wave starts.
    let err = String::from_utf8_lossy(&gpu.stderr);
    assert!(
        err.contains("lock-step wave 1/1: 10 PHIS searches on the GPU"),
        "{err}"
    );
    // … then lock-step batches, rollouts and simulator seconds.
    let f = wall_time_figures(&gpu);
    assert_eq!(f.len(), 8, "{f:?}");
    let (lockstep, batches, rollouts, in_sim) = (f[2], f[5], f[6], f[7]);
    assert!(batches >= 1.0 && rollouts >= batches, "{f:?}");
    assert!(in_sim > 0.0 && in_sim <= lockstep, "{f:?}");
}

/// Whether GPU-backend runs can be tested (lavapipe counts); with
/// PHPUSH_REQUIRE_GPU=1 they must be, and fail loudly if wgpu finds nothing.
fn gpu_there() -> bool {
    std::env::var("PHPUSH_REQUIRE_GPU").as_deref() == Ok("1")
        || !phpush::sim::gpu::list_adapters().is_empty()
}

#[test]
fn lockstep_waves_change_batching_not_plans() {
    if !gpu_there() {
        eprintln!("skipping: wgpu finds no adapter");
        return;
    }
    let run = |wave: &str| {
        let out = tmp(&format!("wave{wave}.jsonl"));
        let o = out.to_str().unwrap();
        let args = [
            "bench",
            "scenes/papallas",
            "--planners",
            "phis,phis+",
            "--backend",
            "gpu",
            "--wave",
            wave,
            "--out",
            o,
        ];
        let res = phpush(&args);
        assert!(
            res.status.success(),
            "{}",
            String::from_utf8_lossy(&res.stderr)
        );
        let mut lines: Vec<String> = bench_lines(&out)
            .into_iter()
            .map(|mut l| {
                l["planning_time_s"] = Value::Null;
                l.to_string()
            })
            .collect();
        lines.sort();
        (lines, wall_time_figures(&res)[5])
    };
    let (one_wave, batches_one) = run("1024");
    let (waves, batches_many) = run("3");
    assert_eq!(one_wave.len(), 20);
    assert_eq!(one_wave, waves);
    assert!(
        batches_many > batches_one,
        "{batches_many} vs {batches_one}"
    );
    let bad = phpush(&["bench", "scenes/papallas", "--wave", "0"]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn bench_sim_json_follows_the_design() {
    let mut backends = vec!["cpu"];
    if gpu_there() {
        backends.push("gpu");
    }
    for b in backends {
        let d = json(&phpush(&[
            "bench-sim",
            "--backend",
            b,
            "--batch",
            "12",
            "--repeat",
            "1",
            "--json",
        ]));
        assert_eq!(d["backend"], b);
        assert!(d["adapter"].as_str().is_some_and(|s| !s.is_empty()));
        assert_eq!(d["jobs"], 12);
        let f = |k: &str| d[k].as_f64().unwrap_or_else(|| panic!("{k} in {d}"));
        let (seconds, substeps, executed) = (f("seconds"), f("substeps"), f("executed_substeps"));
        assert!(
            seconds > 0.0 && substeps >= executed && executed > 0.0,
            "{d}"
        );
        assert!((f("rollouts_per_s") * seconds - 12.0).abs() < 1e-6, "{d}");
        assert!(
            (f("substeps_per_s") * seconds - substeps).abs() < 1e-3 * substeps,
            "{d}"
        );
    }
    let bad = phpush(&["bench-sim", "--batch", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--batch"));
    let bad = phpush(&["bench-sim", "--backend", "cpu", "--workgroup-size", "32"]);
    assert_eq!(bad.status.code(), Some(2));
    let bad = phpush(&["bench-sim", "--backend", "cpu", "--repeat", "1000000000"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr)
            .contains("--repeat must be at most 1000, got 1000000000")
    );
    if gpu_there() {
        let run = |extra: &[&str]| {
            let mut args = vec![
                "bench-sim",
                "--backend",
                "gpu",
                "--batch",
                "64",
                "--repeat",
                "1",
                "--json",
            ];
            args.extend_from_slice(extra);
            json(&phpush(&args))
        };
        // Another width runs the same jobs, and the adapter line says which.
        let (usual, wide) = (run(&[]), run(&["--workgroup-size", "64"]));
        assert_eq!(usual["jobs"], wide["jobs"]);
        assert!(
            wide["adapter"]
                .as_str()
                .unwrap()
                .ends_with("workgroups of 64")
        );
        let too_wide = phpush(&["bench-sim", "--backend", "gpu", "--workgroup-size", "999"]);
        assert_eq!(too_wide.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&too_wide.stderr).contains("--workgroup-size 999"));
    }
}

#[test]
fn the_vulkan_loader_stays_quiet_without_xdg_runtime_dir() {
    // Mesa's loader complains on stderr when XDG_RUNTIME_DIR is unset or not a
    // directory; phpush points it at a private directory first.
    for value in [None, Some("/nonexistent/phpush-test")] {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_phpush"));
        cmd.args([
            "solve",
            "scenes/simple/simple-001.json",
            "--planner",
            "phia+",
        ]);
        match value {
            None => cmd.env_remove("XDG_RUNTIME_DIR"),
            Some(v) => cmd.env("XDG_RUNTIME_DIR", v),
        };
        let out = cmd.output().expect("binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{value:?}: {err}");
        assert!(err.contains("backend:"), "it ran: {err}");
    }
}

#[test]
fn phim_lines_carry_iterations_and_rollouts_and_do_not_depend_on_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let run = |jobs: &str| {
        let out = dir.path().join(format!("r{jobs}.jsonl"));
        let out_s = out.to_string_lossy().into_owned();
        let o = phpush(&[
            "bench",
            "scenes/dense/dense-001.json",
            "scenes/dense/dense-007.json",
            "--planners",
            "phim",
            "--backend",
            "cpu",
            "--pose-noise",
            "0.005",
            "--actuation-noise",
            "0.005",
            "--trials",
            "1",
            "--particles",
            "4",
            // A few expansions show the fields and the determinism as well
            // as a full search.
            "--max-nodes",
            "6",
            "--jobs",
            jobs,
            "--out",
            &out_s,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                assert!(v["iterations"].as_u64().unwrap() >= 1);
                assert!(v["rollouts"].as_u64().unwrap() >= 1);
                v.as_object_mut().unwrap().remove("planning_time_s");
                v
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run("1"), run("2"));
}

#[test]
fn a_bench_runs_on_every_thread_and_at_least_one_per_job() {
    let dir = tempfile::tempdir().unwrap();
    let adapter = |threads: &str, jobs: &str| {
        let out = dir.path().join(format!("t{threads}j{jobs}.jsonl"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_phpush"))
            .args([
                "bench",
                "scenes/fig1",
                "--planners",
                "phia+",
                "--backend",
                "cpu",
            ])
            .args(["--jobs", jobs, "--out", &out.to_string_lossy()])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let line: serde_json::Value =
            serde_json::from_str(std::fs::read_to_string(&out).unwrap().trim()).unwrap();
        line["backend"]["adapter"].as_str().unwrap().to_string()
    };
    // One pair at a time still plans on every thread.
    assert_eq!(adapter("3", "1"), "rapier2d on 3 threads");
    // More pairs than threads start a thread for each.
    assert_eq!(adapter("1", "3"), "rapier2d on 3 threads");
}

/// `phpush solve` of fig1 on rapier2d with `--json` and `extra`.
fn solve_fig1(extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "solve",
        "scenes/fig1/fig1.json",
        "--backend",
        "cpu",
        "--json",
    ];
    args.extend_from_slice(extra);
    phpush(&args)
}

/// The `run` record of a solve that must have succeeded.
fn run_record(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["run"].clone()
}

#[test]
fn discs_spin_by_default_and_fixed_headings_are_recorded_as_old_lines_were() {
    let run = |extra: &[&str]| run_record(&solve_fig1(extra));
    let (spun, fixed) = (run(&[]), run(&["--disc-spin", "false"]));
    // Lines from before spinning was the default carry no such field: they
    // were planned with fixed headings, and still resume as such.
    assert_eq!(spun["settings"]["disc_spin"], true);
    assert!(fixed["settings"].get("disc_spin").is_none());
    assert_ne!(fixed["fingerprint"], spun["fingerprint"]);
    assert_eq!(run(&["--disc-spin"])["fingerprint"], spun["fingerprint"]);
    let bad = solve_fig1(&["--disc-spin", "maybe"]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn eval_dt_is_recorded_checked_and_changes_the_fingerprint() {
    let (default, fine) = (
        run_record(&solve_fig1(&[])),
        run_record(&solve_fig1(&["--eval-dt", "0.002"])),
    );
    assert_eq!(
        default["settings"]["eval_dt_s"],
        phpush::sim::PhysicsParams::default().eval_dt
    );
    assert_eq!(fine["settings"]["eval_dt_s"], 0.002);
    assert_ne!(default["fingerprint"], fine["fingerprint"]);
    for bad in ["0", "-0.01", "1", "nan"] {
        let flag = format!("--eval-dt={bad}");
        let o = solve_fig1(&[&flag]);
        assert_eq!(o.status.code(), Some(2), "--eval-dt {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--eval-dt must be between"), "{bad}: {err}");
    }
}

#[cfg(not(feature = "rerun"))]
#[test]
fn record_without_the_rerun_feature_is_a_usage_error_saying_how_to_build_it() {
    let o = solve_fig1(&["--record", "ep.rrd"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--features rerun"), "{err}");
    assert!(!Path::new("ep.rrd").exists());
}
