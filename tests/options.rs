//! One source of settings: the planner table and `RunOptions` as the
//! library, the CLI and Python (python/tests) all see them.

use crate::common::phpush;

use phpush::planner::{PLANNERS, planner_by_name, planner_names};
use phpush::report::RunOptions;
use serde_json::Value;

/// The bad values of tests/data/bad_options.json, each with the message
/// every front end must give for it (python/tests reads the same file).
fn bad_options() -> Vec<Value> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bad_options.json");
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// `RunOptions` with one field set from JSON, as Python's keywords set it.
fn with_option(option: &str, value: &Value) -> RunOptions {
    let mut map = serde_json::Map::new();
    map.insert(option.into(), value.clone());
    serde_json::from_value(Value::Object(map)).expect("a known option")
}

#[test]
fn the_library_rejects_each_bad_option_with_its_message() {
    for case in bad_options() {
        let opts = with_option(case["option"].as_str().unwrap(), &case["value"]);
        let err = opts.validate().expect_err(&case.to_string()).to_string();
        let want = case["message"].as_str().unwrap();
        assert!(err.starts_with(want), "{err} for {case}");
        assert_eq!(opts.run_settings().unwrap_err().to_string(), err);
    }
    assert!(RunOptions::default().validate().is_ok());
}

#[test]
fn the_cli_rejects_each_bad_option_with_the_librarys_message() {
    for case in bad_options() {
        let flag = format!("{}={}", case["flag"].as_str().unwrap(), case["value"]);
        let o = phpush(&["solve", "scenes/fig1/fig1.json", "--backend", "cpu", &flag]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag}: {err}");
        assert!(
            err.contains(case["message"].as_str().unwrap()),
            "{flag}: {err}"
        );
    }
}

#[test]
fn unknown_options_are_an_error_naming_them() {
    let mut map = serde_json::Map::new();
    map.insert("time_limt".into(), Value::from(5.0));
    let err = serde_json::from_value::<RunOptions>(Value::Object(map)).unwrap_err();
    assert!(err.to_string().contains("time_limt"), "{err}");
}

#[test]
fn every_planner_in_the_table_runs_by_its_name_in_the_library_and_the_cli() {
    let help = String::from_utf8_lossy(&phpush(&["bench", "--help"]).stdout).to_string();
    for spec in PLANNERS {
        assert_eq!(planner_by_name(spec.name).unwrap().name(), spec.name);
        assert!(help.contains(spec.name), "bench --help lacks {}", spec.name);
        let o = phpush(&[
            "solve",
            "scenes/fig1/fig1.json",
            "--planner",
            spec.name,
            "--backend",
            "cpu",
            "--json",
        ]);
        assert!(o.status.code().is_some_and(|c| c <= 1), "{}", spec.name);
        let line: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(line["planner"], spec.name);
    }
    let mut names: Vec<&str> = planner_names().collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(
        names.len(),
        PLANNERS.len(),
        "a planner name is in the table twice"
    );
    assert!(planner_by_name("nope").is_err());
}
