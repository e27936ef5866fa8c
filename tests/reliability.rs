//! A hostile user's bench runs: results files that are not files, two
//! writers at once, loops in scene folders, and values no run can answer.
#![cfg(feature = "cli")]
use crate::common;
use common::phpush;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn fresh_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `d/suite` holding copies of the first two simple scenes.
fn two_scene_suite(d: &Path) -> PathBuf {
    let suite = d.join("suite");
    std::fs::create_dir(&suite).unwrap();
    for f in ["simple-001.json", "simple-002.json"] {
        std::fs::copy(Path::new("scenes/simple").join(f), suite.join(f)).unwrap();
    }
    suite
}

fn refused(o: &Output, want: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(want), "wanted '{want}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `bench scenes/simple --planners phia,ooa --out OUT EXTRA...`.
fn bench(out: &Path, extra: &[&str]) -> Output {
    bench_with(Path::new("scenes/simple"), "phia,ooa", out, extra)
}

/// `bench SCENES --planners PLANNERS --backend cpu --out OUT EXTRA...`.
fn bench_with(scenes: &Path, planners: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "bench",
        scenes.to_str().unwrap(),
        "--planners",
        planners,
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    phpush(&args)
}

#[test]
fn a_results_path_that_is_not_a_regular_file_is_refused_and_left_alone() {
    let d = fresh_dir("not-a-file");
    let dir = d.join("results");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("keep.txt"), "mine").unwrap();
    refused(&bench(&dir, &[]), "is a directory");
    assert_eq!(
        std::fs::read_to_string(dir.join("keep.txt")).unwrap(),
        "mine"
    );
    let target = d.join("real.jsonl");
    std::fs::write(&target, "precious\n").unwrap();
    let link = d.join("link.jsonl");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    refused(&bench(&link, &[]), "is a symbolic link");
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious\n");
    refused(&bench(Path::new("/dev/null"), &[]), "not a regular file");
}

#[test]
fn a_second_writer_is_refused_at_once_and_the_first_keeps_every_line() {
    let d = fresh_dir("two-writers");
    let out = d.join("r.jsonl");
    let o = out.to_str().unwrap();
    let mut first = Command::new(env!("CARGO_BIN_EXE_phpush"))
        .args([
            "bench",
            "scenes/random",
            "--planners",
            "phis",
            "--backend",
            "cpu",
            "--out",
            o,
            "--jobs",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the first run holds the file (it writes the lock at once).
    let lock = d.join("r.jsonl.lock");
    for _ in 0..200 {
        if std::fs::read_to_string(&lock).is_ok_and(|s| !s.is_empty()) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
    let started = std::time::Instant::now();
    let second = phpush(&[
        "bench",
        "scenes/random",
        "--planners",
        "phis",
        "--backend",
        "cpu",
        "--out",
        o,
        "--resume",
    ]);
    refused(&second, "is writing this results file");
    assert!(started.elapsed().as_secs() < 10, "the refusal waited");
    assert!(first.wait().unwrap().success());
    let text = std::fs::read_to_string(&out).unwrap();
    let mut scenes: Vec<String> = text
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["scene"].to_string())
        .collect();
    assert_eq!(scenes.len(), 100);
    scenes.sort();
    scenes.dedup();
    assert_eq!(scenes.len(), 100, "a pair is there twice");
}

#[test]
fn a_resume_rewrites_the_file_byte_for_byte() {
    // Floats round-trip exactly, so keeping the lines changes none of them.
    let d = fresh_dir("roundtrip");
    let out = d.join("r.jsonl");
    assert!(bench(&out, &[]).status.success());
    let before = std::fs::read(&out).unwrap();
    let o = bench(&out, &["--resume"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 pairs to run, 20 already"));
    assert_eq!(std::fs::read(&out).unwrap(), before);
}

#[test]
fn values_no_run_can_answer_exit_2() {
    let d = fresh_dir("bad-values");
    let out = d.join("r.jsonl");
    refused(
        &bench(&out, &["--planners", "phia,phia"]),
        "names phia twice",
    );
    refused(&bench(&out, &["--jobs", "0"]), "--jobs must be between 1");
    refused(
        &bench(&out, &["--jobs", "20000"]),
        "--jobs must be between 1",
    );
    refused(
        &bench(&out, &["--time-limit", "1e20"]),
        "--time-limit must be at most",
    );
    let empty = fresh_dir("empty-folder");
    refused(
        &phpush(&[
            "bench",
            empty.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        "no scene files",
    );
    refused(
        &phpush(&["bench-sim", "--backend", "cpu", "--batch", "100000000"]),
        "--batch must be at most",
    );
    assert!(!out.exists(), "a refused run wrote results");
}

#[test]
fn scene_folders_with_links_and_pipes_list_each_scene_once() {
    let d = fresh_dir("links");
    let a = two_scene_suite(&d);
    // A loop back to the folder itself, a link to a scene, and a FIFO.
    std::os::unix::fs::symlink(&a, a.join("loop")).unwrap();
    std::os::unix::fs::symlink(a.join("simple-001.json"), a.join("again.json")).unwrap();
    let fifo = a.join("pipe.json");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let out = d.join("r.jsonl");
    let o = phpush(&[
        "bench",
        a.to_str().unwrap(),
        "--planners",
        "phia",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("pipe.json: not a regular file"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 2);
}

#[test]
fn table_rows_keep_same_named_folders_apart() {
    let d = fresh_dir("same-names");
    for (tier, f) in [("easy", "simple-001.json"), ("hard", "simple-002.json")] {
        let dir = d.join(tier).join("random");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(Path::new("scenes/simple").join(f), dir.join(f)).unwrap();
    }
    let out = d.join("r.jsonl");
    let o = phpush(&[
        "bench",
        d.join("easy").to_str().unwrap(),
        d.join("hard").to_str().unwrap(),
        "--planners",
        "phia",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let folders: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["folder"].as_str().unwrap())
        .collect();
    assert_eq!(folders, ["easy/random", "hard/random"]);
}

fn line_count(p: &Path) -> usize {
    std::fs::read_to_string(p).map_or(0, |t| t.lines().count())
}

#[test]
fn a_resume_keeps_only_lines_of_this_run_and_these_scenes() {
    let d = fresh_dir("resume-match");
    let suite = two_scene_suite(&d);
    let out = d.join("r.jsonl");
    let run = |extra: &[&str]| {
        let mut args = vec!["--resume"];
        args.extend_from_slice(extra);
        let o = bench_on(&suite, &out, &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    assert!(run(&[]).contains("2 pairs to run, 0 already"));
    assert!(run(&[]).contains("0 pairs to run, 2 already"));
    // Another seed is another run: nothing is resumed, and the old file is kept aside.
    let err = run(&["--seed", "3"]);
    assert!(err.contains("2 pairs to run, 0 already"), "{err}");
    assert!(
        err.contains("were copied") || err.contains("copied to"),
        "{err}"
    );
    // The same file spelled another way is the same scene.
    let other = format!("{}/./", suite.display());
    let o = phpush(&[
        "bench",
        &other,
        "--planners",
        "phia",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
        "--resume",
        "--seed",
        "3",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 pairs to run, 2 already"));
    // A scene whose content changed is run again; the other is kept.
    let f = suite.join("simple-002.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
    v["target"][1] = serde_json::json!(v["target"][1].as_f64().unwrap() + 0.001);
    std::fs::write(&f, v.to_string()).unwrap();
    let err = run(&["--seed", "3"]);
    assert!(err.contains("1 pairs to run, 1 already"), "{err}");
    assert_eq!(line_count(&out), 2);
}

#[test]
fn merge_refuses_shards_of_different_runs_or_splits() {
    let d = fresh_dir("merge-checks");
    let shard = |name: &str, spec: &str, seed: &str| {
        let out = d.join(name);
        let o = bench(&out, &["--shard", spec, "--seed", seed]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let a = shard("a.jsonl", "1/3", "0");
    let b = shard("b.jsonl", "2/3", "0");
    let c = shard("c.jsonl", "2/3", "7");
    let e = shard("e.jsonl", "2/4", "0");
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    let ok = phpush(&["merge", &s(&a), &s(&b)]);
    assert!(ok.status.success());
    assert!(String::from_utf8_lossy(&ok.stderr).contains("missing shards: 3/3"));
    refused(&phpush(&["merge", &s(&a), &s(&c)]), "other settings");
    refused(&phpush(&["merge", &s(&a), &s(&e)]), "different ways");
    refused(&phpush(&["merge", "/dev/urandom"]), "not a regular file");
    let junk = d.join("junk.jsonl");
    std::fs::write(&junk, "hello\n{\"a\": 1}\n").unwrap();
    refused(
        &phpush(&["merge", junk.to_str().unwrap()]),
        "no phpush bench result lines",
    );
}

#[test]
fn small_inputs_that_used_to_slip_through() {
    let d = fresh_dir("small-inputs");
    // A scene saved with a byte-order mark loads.
    let text = std::fs::read_to_string("scenes/fig1/fig1.json").unwrap();
    let bom = d.join("bom.json");
    std::fs::write(&bom, format!("\u{feff}{text}")).unwrap();
    let o = phpush(&["inspect", bom.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // An empty point cloud is not a diagram.
    let csv = d.join("empty.csv");
    std::fs::write(&csv, "x,y\n").unwrap();
    refused(&phpush(&["h0", csv.to_str().unwrap()]), "holds no x,y rows");
    for nu in ["-1", "NaN", "1e300"] {
        refused(
            &phpush(&["inspect", "scenes/fig1/fig1.json", &format!("--nu={nu}")]),
            "--nu must be",
        );
    }
    // A plan drawn on another scene than its own.
    let plan = d.join("plan.json");
    common::write_fig1_plan(&plan);
    let svg = d.join("x.svg");
    refused(
        &phpush(&[
            "render",
            "scenes/papallas/s1.json",
            "--plan",
            plan.to_str().unwrap(),
            "-o",
            svg.to_str().unwrap(),
        ]),
        "a plan for another scene",
    );
    // A name with control characters still gives an SVG that parses.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["name"] = serde_json::json!("bad\u{1}name\u{7}");
    let named = d.join("named.json");
    std::fs::write(&named, v.to_string()).unwrap();
    let o = phpush(&[
        "render",
        named.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc = std::fs::read_to_string(&svg).unwrap();
    assert!(
        roxmltree::Document::parse(&doc).is_ok(),
        "the SVG does not parse"
    );
    // A report path that cannot be made fails before any pair runs.
    let out = d.join("r.jsonl");
    let o = bench(&out, &["--report", "/dev/null/report"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(line_count(&out), 0, "the run went ahead");
}

#[test]
fn a_scene_may_set_every_arm_field() {
    // push_height and max_force are the 3D evaluator's; a scene can set them.
    let d = fresh_dir("arm-fields");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("scenes/fig1/fig1.json").unwrap()).unwrap();
    v["arm"] = serde_json::json!({"push_height": 0.03, "max_force": 35.0});
    let f = d.join("arm.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let s = phpush::scene::load_scene(&f).unwrap();
    assert_eq!((s.arm.push_height, s.arm.max_force), (Some(0.03), 35.0));
    v["arm"] = serde_json::json!({"max_force": -1.0});
    std::fs::write(&f, v.to_string()).unwrap();
    assert!(phpush::scene::load_scene(&f).is_err());
}

/// The largest scene the loader accepts: 10,000 cylinders scattered on a
/// 12 m shelf, none overlapping (a grid of cells keeps the draw linear).
fn largest_scene(path: &Path) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let (size, gap) = (12.0, 0.07);
    let cell = |p: [f64; 2]| ((p[0] / gap) as i64, (p[1] / gap) as i64);
    let target = [size - 0.05, size / 2.0];
    let mut grid: std::collections::HashMap<(i64, i64), Vec<[f64; 2]>> = Default::default();
    let mut obstacles = Vec::new();
    while obstacles.len() < 10_000 {
        let p = [
            rng.random_range(0.1..size - 0.1),
            rng.random_range(0.1..size - 0.1),
        ];
        let (cx, cy) = cell(p);
        let near = |q: &[f64; 2]| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) < gap * gap;
        let crowded = (-1..=1).any(|dx| {
            (-1..=1).any(|dy| {
                grid.get(&(cx + dx, cy + dy))
                    .is_some_and(|v| v.iter().any(near))
            })
        });
        if crowded || near(&target) {
            continue;
        }
        grid.entry((cx, cy)).or_default().push(p);
        obstacles.push(p);
    }
    let scene = serde_json::json!({
        "units": "m", "shelf": {"depth": size, "width": size}, "object_radius": 0.03,
        "target": target, "obstacles": obstacles,
    });
    std::fs::write(path, scene.to_string()).unwrap();
}

#[test]
fn the_largest_scene_keeps_a_one_second_limit_and_reports_its_budget() {
    // One second is the case (it planned for 468 s); 10% over it is
    // what the time limit promises, on any scene the loader accepts.
    let d = fresh_dir("largest");
    let path = d.join("largest.json");
    largest_scene(&path);
    for planner in ["phis+", "phia+", "rphis"] {
        let o = phpush(&[
            "solve",
            path.to_str().unwrap(),
            "--planner",
            planner,
            "--backend",
            "cpu",
            "--time-limit",
            "1",
            "--json",
        ]);
        // Exit 1: a plan that was not solved.
        assert_eq!(
            o.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let took = v["planning_time_s"].as_f64().unwrap();
        assert!(took <= 1.1, "{planner} planned for {took} s");
        assert_eq!(v["status"], "budget", "{planner}: a cut search is a budget");
    }
}

/// `phpush args` with stdout, or stderr, on a full disk.
fn onto_full_disk(args: &[&str], stderr_too: bool) -> Output {
    let full = || Stdio::from(std::fs::File::create("/dev/full").unwrap());
    let mut c = Command::new(env!("CARGO_BIN_EXE_phpush"));
    c.args(args).stdout(full());
    if stderr_too {
        c.stderr(full());
    }
    c.output().unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_on_stdout_is_exit_2_and_on_stderr_loses_no_result() {
    let d = fresh_dir("full-disk");
    let plan = d.join("plan.json");
    common::write_fig1_plan(&plan);
    let plan = plan.to_str().unwrap();
    let pts = d.join("pts.csv");
    std::fs::write(&pts, "0,0\n1,0\n").unwrap();
    let fig1 = "scenes/fig1/fig1.json";
    let cases: [&[&str]; 6] = [
        &["inspect", fig1],
        &["inspect", fig1, "--json"],
        &["h0", pts.to_str().unwrap()],
        &["solve", fig1, "--planner", "phia", "--backend", "cpu"],
        &["export", plan, "--shelf-pose=1,0,0.7,0"],
        &["bench-sim", "--backend", "cpu", "--batch", "4", "--json"],
    ];
    for args in cases {
        refused(&onto_full_disk(args, false), "standard output");
    }
    // With stderr full too the run still ends, exit 2, and nothing panics.
    let o = onto_full_disk(&["inspect", fig1], true);
    assert_eq!(o.status.code(), Some(2));
    // A bench whose progress cannot be written still writes its results.
    let out = d.join("results.jsonl");
    let o = onto_full_disk(
        &[
            "bench",
            "scenes/simple",
            "--planners",
            "phia",
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ],
        true,
    );
    assert_eq!(o.status.code(), Some(2), "the table could not be printed");
    assert_eq!(line_count(&out), 10, "every result line was written");
}

#[cfg(unix)]
#[test]
fn no_command_writes_through_a_link_onto_an_input_or_into_a_missing_folder() {
    let d = fresh_dir("not-ours");
    let outside = d.join("outside.txt");
    std::fs::write(&outside, "not phpush's").unwrap();
    let unchanged = |what: &str| {
        assert_eq!(
            std::fs::read_to_string(&outside).unwrap(),
            "not phpush's",
            "{what} wrote through the link"
        );
    };
    // gen --force: a scene name in --out is a link to a file elsewhere.
    let gen_out = d.join("gen");
    std::fs::create_dir(&gen_out).unwrap();
    std::os::unix::fs::symlink(&outside, gen_out.join("random-001.json")).unwrap();
    let generate = |out: &Path| {
        phpush(&[
            "gen",
            "--kind",
            "random",
            "--count",
            "1",
            "--seed",
            "1",
            "--force",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    refused(&generate(&gen_out), "is a symbolic link");
    unchanged("gen --force");
    refused(&generate(&d.join("no/such/folder")), "does not exist");
    assert!(!d.join("no").exists(), "gen made the missing folders");
    // render -o and export -o through a link, and onto their own input.
    let link = d.join("link.svg");
    std::os::unix::fs::symlink(&outside, &link).unwrap();
    let fig1 = "scenes/fig1/fig1.json";
    refused(
        &phpush(&["render", fig1, "-o", link.to_str().unwrap()]),
        "is a symbolic link",
    );
    unchanged("render -o");
    let scene = d.join("fig1.json");
    std::fs::copy(fig1, &scene).unwrap();
    let before = std::fs::read(&scene).unwrap();
    let s = scene.to_str().unwrap();
    refused(
        &phpush(&["render", s, "-o", s]),
        "is one of this command's inputs",
    );
    let plan = d.join("plan.json");
    common::write_fig1_plan(&plan);
    let p = plan.to_str().unwrap();
    refused(
        &phpush(&[
            "export",
            p,
            "--shelf-pose=1,0,0.7,0",
            "-o",
            link.to_str().unwrap(),
        ]),
        "is a symbolic link",
    );
    unchanged("export -o");
    refused(
        &phpush(&["export", p, "--shelf-pose=1,0,0.7,0", "-o", p]),
        "is one of this command's inputs",
    );
    // bench --out: a scene of its own, a file inside a folder it reads, a
    // missing folder.
    let suite = two_scene_suite(&d);
    let one = suite.join("simple-001.json");
    let scene_before = std::fs::read(&one).unwrap();
    refused(
        &bench_on(&suite, &one, &[]),
        "is one of this command's inputs",
    );
    assert_eq!(std::fs::read(&one).unwrap(), scene_before);
    refused(
        &bench_on(&suite, &suite.join("results.jsonl"), &[]),
        "a folder this run reads scenes from",
    );
    let missing = d.join("nonexistent/dir/x.jsonl");
    refused(&bench_on(&suite, &missing, &[]), "does not exist");
    assert!(!d.join("nonexistent").exists());
    // merge --out onto one of its shards.
    let shard = d.join("shard.jsonl");
    assert!(bench_on(&suite, &shard, &[]).status.success());
    let shard_before = std::fs::read(&shard).unwrap();
    let sh = shard.to_str().unwrap();
    refused(
        &phpush(&["merge", sh, "--out", sh]),
        "is one of this command's inputs",
    );
    assert_eq!(std::fs::read(&shard).unwrap(), shard_before);
    assert_eq!(std::fs::read(&scene).unwrap(), before);
}

/// `bench SUITE --planners phia --out OUT EXTRA...`.
fn bench_on(suite: &Path, out: &Path, extra: &[&str]) -> Output {
    bench_with(suite, "phia", out, extra)
}

#[cfg(unix)]
#[test]
fn results_files_take_the_umask_and_a_resume_keeps_their_mode() {
    use std::os::unix::fs::PermissionsExt;
    let d = fresh_dir("modes");
    let suite = two_scene_suite(&d);
    let out = d.join("results.jsonl");
    let bin = env!("CARGO_BIN_EXE_phpush");
    let o = Command::new("sh")
        .args(["-c", "umask 027; exec \"$0\" \"$@\"", bin, "bench"])
        .arg(&suite)
        .args(["--planners", "phia", "--backend", "cpu", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&out), 0o640, "0666 less the umask");
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o604)).unwrap();
    assert!(bench_on(&suite, &out, &["--resume"]).status.success());
    assert_eq!(mode(&out), 0o604, "the resume kept the file's mode");
    // As root, a file of another user is rewritten and stays theirs.
    use std::os::unix::fs::MetadataExt;
    if std::os::unix::fs::chown(&out, Some(4321), Some(4321)).is_ok() {
        assert!(bench_on(&suite, &out, &["--resume"]).status.success());
        let m = std::fs::metadata(&out).unwrap();
        assert_eq!(
            (m.uid(), m.gid()),
            (4321, 4321),
            "the resume kept the owner"
        );
        assert_eq!(mode(&out), 0o604);
    }
    // A file its user may not write is not replaced (root may write anything).
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o444)).unwrap();
    let root = std::fs::OpenOptions::new().write(true).open(&out).is_ok();
    if !root {
        refused(&bench_on(&suite, &out, &["--resume"]), "ermission denied");
    }
}

#[test]
fn merge_and_resume_refuse_or_report_lines_they_cannot_take() {
    let d = fresh_dir("merge-strict");
    let full = d.join("full.jsonl");
    assert!(bench(&full, &[]).status.success());
    let text = std::fs::read_to_string(&full).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 20);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let write = |name: &str, body: String| {
        let p = d.join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    let joined = |ls: &[String]| ls.iter().map(|l| format!("{l}\n")).collect::<String>();
    let owned: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    // A garbage line in the middle, and a last line cut short.
    let mut garbage = owned.clone();
    garbage.insert(1, "not a result".into());
    let garbage = write("garbage.jsonl", joined(&garbage));
    refused(
        &phpush(&["merge", &s(&garbage)]),
        "line 2: 1 lines are not result lines",
    );
    let o = phpush(&["merge", &s(&garbage), "--skip-bad-lines"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("skipped 1 bad lines (line 2)"));
    let cut = write("cut.jsonl", joined(&owned) + &lines[0][..40]);
    refused(&phpush(&["merge", &s(&cut)]), "line 21:");
    // One pair with two results, in one file and across two.
    let other = lines[0].replacen("\"nodes_expanded\":", "\"nodes_expanded\":1", 1);
    assert_ne!(other, lines[0]);
    let mut twice = owned.clone();
    twice.push(other.clone());
    let twice = write("twice.jsonl", joined(&twice));
    refused(
        &phpush(&["merge", &s(&twice)]),
        "repeat a pair with another result",
    );
    let second = write("second.jsonl", joined(std::slice::from_ref(&other)));
    refused(
        &phpush(&["merge", &s(&full), &s(&second)]),
        "has another result than in an earlier file",
    );
    // The same scene with another content, and a file of two shards.
    let v: serde_json::Value = serde_json::from_str(lines[1]).unwrap();
    let hash = v["scene_hash"].as_str().unwrap();
    let rehashed = write(
        "rehashed.jsonl",
        joined(&[lines[1].replace(hash, "0123456789abcdef")]),
    );
    refused(
        &phpush(&["merge", &s(&full), &s(&rehashed)]),
        "the shards ran different scenes",
    );
    let sharded: Vec<String> = lines[..2]
        .iter()
        .zip(["1/2", "2/2"])
        .map(|(l, k)| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["shard"] = k.into();
            v.to_string()
        })
        .collect();
    let sharded = write("sharded.jsonl", joined(&sharded));
    refused(
        &phpush(&["merge", &s(&sharded)]),
        "holds lines of different shards",
    );
    // A resume says which lines it set apart and why, and keeps a copy.
    let resumed = write("resumed.jsonl", std::fs::read_to_string(&twice).unwrap());
    refused(
        &bench(&resumed, &["--resume"]),
        "line 21: 1 lines are not result lines or repeat",
    );
    let with_garbage = write(
        "with-garbage.jsonl",
        std::fs::read_to_string(&garbage).unwrap(),
    );
    refused(&bench(&with_garbage, &["--resume"]), "line 2: 1 lines");
    let o = bench(&resumed, &["--resume", "--skip-bad-lines"]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("1 repeat a pair with another result (line 21"),
        "{err}"
    );
    assert!(!err.contains("other settings"), "{err}");
    let copies = std::fs::read_dir(&d)
        .unwrap()
        .filter(|e| {
            let n = e.as_ref().unwrap().file_name();
            let n = n.to_string_lossy();
            n.starts_with("resumed.jsonl.") && n.ends_with(".bak")
        })
        .count();
    assert_eq!(copies, 1);
}

#[test]
fn messages_name_the_right_line_and_numbers_a_person_can_read() {
    let d = fresh_dir("messages");
    let csv = d.join("pts.csv");
    std::fs::write(&csv, "x,y\n# a comment\n0,0\n\n\r\n1,oops\n").unwrap();
    refused(&phpush(&["h0", csv.to_str().unwrap()]), "line 6: 'oops'");
    std::fs::write(&csv, "0,0\n1e308,0\n-1e308,0\n").unwrap();
    let o = phpush(&["h0", csv.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.matches("[0, 1e308)").count(), 2, "{text}");
    assert_eq!(text.matches("inf)").count(), 1, "{text}");
    refused(
        &phpush(&["merge", d.to_str().unwrap()]),
        "merge reads results files",
    );
    refused(
        &phpush(&["solve", "scenes/fig1/fig1.json", "--time-limit", "1e308"]),
        "got 1e308",
    );
}

/// `phpush args` with files limited to `kib` KiB (SIGXFSZ ignored, so a
/// write past it fails as on a full disk).
#[cfg(target_os = "linux")]
fn with_file_limit(kib: u64, args: &[&str]) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg(format!("trap '' XFSZ; ulimit -f {kib}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_phpush"))
        .args(args)
        .output()
        .unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_write_that_fails_midway_leaves_the_old_file_whole_and_no_stray_one() {
    let d = fresh_dir("write-fails");
    let plan = d.join("plan.json");
    common::write_fig1_plan(&plan);
    let traj = d.join("traj.csv");
    std::fs::write(&traj, "the old trajectory\n").unwrap();
    let o = with_file_limit(
        8,
        &[
            "export",
            plan.to_str().unwrap(),
            "--shelf-pose=1,0,0.7,0",
            "--rate",
            "10000",
            "-o",
            traj.to_str().unwrap(),
        ],
    );
    refused(&o, "traj.csv");
    assert_eq!(
        std::fs::read_to_string(&traj).unwrap(),
        "the old trajectory\n"
    );
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "a temporary file was left: {names:?}");
}
