//! Pictures are checked by parsing the SVG: what a reader must see is there.
#![cfg(feature = "cli")]
use std::process::Command;

use phpush::render::{
    DISC_VERTICES, PALETTE, PlanPicture, REGION_RGB, TARGET_RGB, THUMB_VERTICES, render_scene,
};
use phpush::scene::load_scene;

fn hex((r, g, b): (u8, u8, u8)) -> String {
    format!("#{r:02X}{g:02X}{b:02X}")
}

fn points(node: &roxmltree::Node) -> usize {
    node.attribute("points")
        .map_or(0, |p| p.split_whitespace().count())
}

struct Svg(String);

impl Svg {
    fn doc(&self) -> roxmltree::Document<'_> {
        roxmltree::Document::parse(&self.0).expect("well-formed SVG")
    }
    fn count(&self, tag: &str, pred: impl Fn(&roxmltree::Node) -> bool) -> usize {
        self.doc()
            .descendants()
            .filter(|n| n.has_tag_name(tag) && pred(n))
            .count()
    }
    fn has_text(&self, s: &str) -> bool {
        self.doc()
            .descendants()
            .any(|n| n.has_tag_name("text") && n.text().is_some_and(|t| t.trim() == s))
    }
}

fn solve_json(scene: &str, planner: &str) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_phpush"))
        .args([
            "solve",
            scene,
            "--planner",
            planner,
            "--backend",
            "cpu",
            "--json",
        ])
        .output()
        .unwrap();
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn scene_picture_shows_discs_target_region_diagram_and_every_push() {
    let scene = load_scene("scenes/fig1/fig1.json".as_ref()).unwrap();
    // GRTC pushes fig1's blockers one at a time: a plan of several pushes.
    let doc = solve_json("scenes/fig1/fig1.json", "grtc");
    let plan = PlanPicture::from_solve_json(&doc).unwrap();
    assert!(plan.pushes.len() >= 2, "{} pushes", plan.pushes.len());
    let svg = Svg(render_scene(&scene, None, Some(&plan)).unwrap());
    // One disc per object in the main panel, the target in its own colour.
    let discs = svg.count("polygon", |n| points(n) == DISC_VERTICES);
    assert_eq!(discs, scene.obstacles.len() + 1);
    let target = svg.count("polygon", |n| {
        points(n) == DISC_VERTICES && n.attribute("fill") == Some(&hex(TARGET_RGB))
    });
    assert_eq!(target, 1);
    // The path region polygon (main panel plus one per small multiple).
    let regions = svg.count("polygon", |n| {
        points(n) == 4 && n.attribute("fill") == Some(&hex(REGION_RGB))
    });
    assert_eq!(regions, 1 + plan.states.len());
    // Small multiples: every object again after each push.
    let thumbs = svg.count("polygon", |n| points(n) == THUMB_VERTICES);
    assert_eq!(thumbs, plan.states.len() * (scene.obstacles.len() + 1));
    // One drawn path per push, in its own colour, through all its waypoints.
    for (k, wps) in plan.pushes.iter().enumerate() {
        let c = hex(PALETTE[k % PALETTE.len()]);
        let paths = svg.count("polyline", |n| {
            n.attribute("stroke") == Some(&c) && points(n) == wps.len()
        });
        assert_eq!(paths, 1, "push {}", k + 1);
        assert!(
            svg.has_text(&format!("{}", k + 1)),
            "push {} is numbered",
            k + 1
        );
    }
    // The diagram panel has labelled axes, h, the radii and a legend.
    for label in [
        "birth (m)",
        "death (m)",
        "x, depth (m)",
        "y, width (m)",
        "target",
        "persistent radii R_ν",
        "candidates R_ν,h",
        "h = 0.0798 m",
    ] {
        assert!(svg.has_text(label), "missing text '{label}'");
    }
}

#[test]
fn jammed_and_stalled_pushes_are_marked() {
    let scene = load_scene("scenes/fig1/fig1.json".as_ref()).unwrap();
    let mut doc = solve_json("scenes/fig1/fig1.json", "grtc");
    for k in 0..doc["actions"].as_array().map_or(0, Vec::len) {
        doc["actions"][k]["stalled"] = serde_json::Value::Bool(false);
        doc["actions"][k]["jammed"] = serde_json::Value::Bool(false);
    }
    let plain = Svg(render_scene(
        &scene,
        None,
        Some(&PlanPicture::from_solve_json(&doc).unwrap()),
    )
    .unwrap());
    assert!(!plain.has_text("stalled") && !plain.has_text("jammed"));
    doc["actions"][0]["stalled"] = serde_json::Value::Bool(true);
    doc["actions"][1]["jammed"] = serde_json::Value::Bool(true);
    let plan = PlanPicture::from_solve_json(&doc).unwrap();
    assert_eq!(plan.marks[..2], [Some("stalled"), Some("jammed")]);
    assert!(plan.marks[2..].iter().all(Option::is_none));
    let svg = Svg(render_scene(&scene, None, Some(&plan)).unwrap());
    for label in ["stalled", "jammed", "push 1 (stalled)", "push 2 (jammed)"] {
        assert!(svg.has_text(label), "lacks '{label}'");
    }
}

#[test]
fn tilted_region_is_drawn_rotated() {
    let scene = load_scene("scenes/random/random-004.json".as_ref()).unwrap();
    let svg = Svg(render_scene(&scene, None, None).unwrap());
    let doc = svg.doc();
    let region = doc
        .descendants()
        .find(|n| n.has_tag_name("polygon") && n.attribute("fill") == Some(&hex(REGION_RGB)))
        .unwrap();
    let pts: Vec<(f64, f64)> = region
        .attribute("points")
        .unwrap()
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    // A tilted band has no two corners on one horizontal line.
    assert!(pts[0].1 != pts[1].1 && pts[1].1 != pts[2].1, "{pts:?}");
}

#[test]
fn render_command_writes_the_picture_and_rejects_a_bad_plan() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let out = dir.join("fig1.svg");
    let bad = dir.join("bad_plan.json");
    std::fs::write(&bad, "{\"actions\": 3}").unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_phpush"))
            .args(args)
            .output()
            .unwrap()
    };
    let ok = run(&[
        "render",
        "scenes/fig1/fig1.json",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(ok.status.success());
    assert!(Svg(std::fs::read_to_string(&out).unwrap()).has_text("birth (m)"));
    let e = run(&[
        "render",
        "scenes/fig1/fig1.json",
        "--plan",
        bad.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(e.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&e.stderr).contains("bad_plan.json: no \"actions\" list"));
}

#[test]
fn bench_report_writes_the_table_and_four_labelled_charts() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("report");
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("r.jsonl");
    let run = Command::new(env!("CARGO_BIN_EXE_phpush"))
        .args([
            "bench",
            "scenes/simple",
            "scenes/fig1",
            "--planners",
            "phia+,grtc",
            "--backend",
            "cpu",
        ])
        .args([
            "--out",
            out.to_str().unwrap(),
            "--report",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("| simple | phia+ | 0 | 10 |") && md.contains("| fig1 | grtc | 0 | 1 |"));
    for (file, axis) in [
        ("success", "success (%)"),
        ("actions", "pushes"),
        ("planning", "planning time (s)"),
        ("execution", "execution time (s)"),
    ] {
        let svg = Svg(std::fs::read_to_string(dir.join(format!("{file}.svg"))).unwrap());
        for label in [axis, "scene folder", "phia+", "grtc", "simple", "fig1"] {
            assert!(svg.has_text(label), "{file}.svg lacks '{label}'");
        }
        // Two folders × two planners, each bar in its planner's colour.
        for c in &PALETTE[..2] {
            let bars = svg.count("rect", |n| n.attribute("fill") == Some(&hex(*c)));
            assert_eq!(bars, 2 + 1, "{file}.svg: two bars and a legend swatch");
        }
        assert!(md.contains(&format!("({file}.svg)")));
        if file == "success" {
            // A share's axis ends at 100%, not above it.
            assert!(
                svg.has_text("100.0") && !svg.has_text("110.0"),
                "success.svg's axis"
            );
        }
    }
}
