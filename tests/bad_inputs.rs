//! Every file of tests/bad_inputs/ through the real binary: exit 2, a message
//! naming the file and the problem, and never a panic.
#![cfg(feature = "cli")]
use crate::common;
use common::phpush;
use std::path::Path;

fn assert_refused(args: &[&str], file: &str, expect: &str) {
    let out = phpush(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.contains(file),
        "{args:?}: the message does not name the file: {err}"
    );
    assert!(
        err.contains(expect),
        "{args:?}: wanted '{expect}' in: {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{args:?}: {err}"
    );
    assert!(
        out.stdout.is_empty(),
        "{args:?}: printed a result for bad input"
    );
}

#[test]
fn every_bad_input_is_refused_with_a_clear_message() {
    let dir = Path::new("tests/bad_inputs");
    let cases: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("cases.json")).unwrap()).unwrap();
    let cases = cases.as_array().unwrap();
    assert!(cases.len() >= 25);
    for c in cases {
        let file = c["file"].as_str().unwrap();
        let path = dir.join(file);
        let p = path.to_str().unwrap();
        let expect = c["expect"].as_str().unwrap();
        match c["command"].as_str().unwrap() {
            "h0" => assert_refused(&["h0", p], file, expect),
            _ => {
                // The same loader serves every command that reads a scene.
                assert_refused(&["inspect", p], file, expect);
                assert_refused(&["inspect", "--json", p], file, expect);
                assert_refused(
                    &["solve", p, "--planner", "phia", "--backend", "cpu"],
                    file,
                    expect,
                );
                let svg = std::env::temp_dir().join("phpush-bad.svg");
                assert_refused(&["render", p, "-o", svg.to_str().unwrap()], file, expect);
            }
        }
    }
}

#[test]
fn a_scene_of_100000_obstacles_is_refused_clearly() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("huge_scene.json");
    let obstacles: Vec<[f64; 2]> = (0..100_000)
        .map(|i| {
            [
                0.1 + 0.07 * (i % 8000) as f64,
                0.1 + 0.07 * (i / 8000) as f64,
            ]
        })
        .collect();
    let scene = serde_json::json!({
        "units": "m", "shelf": {"depth": 100.0, "width": 100.0}, "object_radius": 0.03,
        "target": [99.0, 50.0], "obstacles": obstacles,
    });
    std::fs::write(&path, scene.to_string()).unwrap();
    assert_refused(
        &[
            "solve",
            path.to_str().unwrap(),
            "--planner",
            "phia",
            "--backend",
            "cpu",
        ],
        "huge_scene.json",
        "100000 obstacles is more than phpush plans for (at most 10000)",
    );
}

#[test]
fn a_scene_of_10000_obstacles_is_inspected() {
    // The largest accepted scene still loads and analyses quickly.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("big_scene.json");
    let obstacles: Vec<[f64; 2]> = (0..10_000)
        .map(|i| [0.1 + 0.07 * (i % 100) as f64, 0.1 + 0.07 * (i / 100) as f64])
        .collect();
    let scene = serde_json::json!({
        "units": "m", "shelf": {"depth": 7.5, "width": 7.5}, "object_radius": 0.03,
        "target": [7.45, 3.5], "obstacles": obstacles,
    });
    std::fs::write(&path, scene.to_string()).unwrap();
    let out = phpush(&["inspect", "--json", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["path_region"]["obstacles"].as_array().unwrap().len() > 100);
}
