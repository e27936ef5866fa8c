//! The loader's messages name the problem precisely, and nothing panics.
use std::path::Path;

use phpush::scene::parse_scene;

const GOOD: &str = r#"{
  "name": "t", "units": "m",
  "shelf": {"depth": 0.6, "width": 0.6},
  "object_radius": 0.03, "object_height": 0.1,
  "target": [0.5, 0.3],
  "obstacles": [[0.1, 0.1], [0.2, 0.2], [0.3, 0.3], [0.2, 0.4]]
}"#;

fn err(text: &str) -> String {
    match parse_scene(text.as_bytes(), Path::new("bad.json")) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

fn with(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replace(from, to)
}

#[test]
fn good_scene_loads_with_defaults() {
    let s = parse_scene(GOOD.as_bytes(), Path::new("good.json")).unwrap();
    assert_eq!(s.arm.radius, 0.04);
    assert!((s.min_gap() - 0.0798).abs() < 1e-12);
    assert!((s.corridor_half_width() - 0.07).abs() < 1e-12);
}

#[test]
fn arm_overrides_the_defaults() {
    let t = with(
        r#""units": "m","#,
        r#""units": "m", "arm": {"radius": 0.05},"#,
    );
    let s = parse_scene(t.as_bytes(), Path::new("a.json")).unwrap();
    assert_eq!(s.arm.radius, 0.05);
    assert_eq!(s.arm.speed, 0.1);
}

#[test]
fn messages_name_the_file_and_the_problem() {
    let cases = [
        (
            with("[0.3, 0.3]", "[0.1, 0.1042]"),
            "bad.json: obstacle 0 overlaps obstacle 2 by 55.8 mm",
        ),
        (
            with("[0.2, 0.4]", "[0.2, 0.582]"),
            "obstacle 3 lies 12.0 mm outside the N wall",
        ),
        (
            with("[0.1, 0.1]", "[0.1, 0.02]"),
            "obstacle 0 lies 10.0 mm outside the S wall",
        ),
        (
            with("[0.1, 0.1]", "[0.01, 0.1]"),
            "obstacle 0 lies 20.0 mm over the open edge",
        ),
        (
            with("[0.5, 0.3]", "[0.59, 0.3]"),
            "the target lies 20.0 mm outside the back wall",
        ),
        (
            with("[0.5, 0.3]", "[0.2, 0.45]"),
            "the target overlaps obstacle 3 by 10.0 mm",
        ),
        (
            with(r#""name": "t","#, r#""name": "t", "colour": "red","#),
            "unknown key 'colour'",
        ),
        (
            with(r#""depth": 0.6"#, r#""depth": 0.6, "height": 1"#),
            "unknown key 'shelf.height'",
        ),
        (
            with(r#""units": "m""#, r#""units": "mm""#),
            "units must be \"m\"",
        ),
        (
            with(r#""object_radius": 0.03"#, r#""object_radius": -0.03"#),
            "object_radius must be a positive",
        ),
        (
            with(r#""depth": 0.6"#, r#""depth": 0"#),
            "shelf.depth must be a positive",
        ),
        (
            with(r#""width": 0.6"#, r#""width": 0.1"#),
            "narrower than the arm's corridor",
        ),
        (
            with(r#""depth": 0.6"#, r#""depth": 1e300"#),
            "shelf.depth = 1e300 m is out of range (1 mm to 100 m)",
        ),
        (
            with(r#""object_radius": 0.03"#, r#""object_radius": 0.00001"#),
            "object_radius = 1e-5 m is out of range (1 mm to 100 m)",
        ),
        (
            with(
                r#""units": "m","#,
                r#""units": "m", "arm": {"speed": 1e-300},"#,
            ),
            "arm.speed must be between 0.01 and 10 m/s, found 1e-300",
        ),
        (
            with(r#""units": "m","#, r#""units": "m", "arm": {"speed": -1},"#),
            "arm.speed must be between 0.01 and 10 m/s, found -1",
        ),
        (
            with(
                r#""units": "m","#,
                r#""units": "m", "arm": {"max_force": 0},"#,
            ),
            "arm.max_force must be between 0.01 and 10000 N, found 0",
        ),
        (with(r#""depth": 0.6"#, r#""depth": 1e400"#), "invalid JSON"),
        (with("[0.1, 0.1]", "[0.1]"), "obstacles[0]"),
        (
            with(r#""target": [0.5, 0.3],"#, ""),
            "missing field `target`",
        ),
        (with("0.03,", "\"big\","), "object_radius"),
        (GOOD[..GOOD.len() / 2].to_string(), "invalid JSON"),
        (String::new(), "empty file"),
        ("[1, 2]".to_string(), "expected a JSON object"),
    ];
    for (text, want) in cases {
        let got = err(&text);
        assert!(got.starts_with("bad.json: "), "{got}");
        assert!(got.contains(want), "wanted '{want}' in '{got}'");
    }
}

#[test]
fn binary_garbage_is_an_error_not_a_panic() {
    let junk: Vec<u8> = (0..512u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    assert!(parse_scene(&junk, Path::new("junk.json")).is_err());
}

#[test]
fn empty_obstacle_list_is_valid() {
    let t = with(r#"[[0.1, 0.1], [0.2, 0.2], [0.3, 0.3], [0.2, 0.4]]"#, "[]");
    assert!(parse_scene(t.as_bytes(), Path::new("e.json")).is_ok());
}
