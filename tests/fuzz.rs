//! Property tests: no bytes and no JSON value make the scene or CSV parsers
//! panic, and whatever they accept is a valid scene. Bounded to run in CI.
use std::path::Path;

use phpush::points::parse_points_csv;
use phpush::scene::parse_scene;
use proptest::prelude::*;
use serde_json::{Value, json};

fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<f64>()
            .prop_map(|f| serde_json::Number::from_f64(f).map_or(Value::Null, Value::Number)),
        (-1e3..1e3f64).prop_map(|f| json!(f)),
        any::<i64>().prop_map(Value::from),
        "[a-z_]{0,12}".prop_map(Value::from),
        Just(json!("m")),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
            prop::collection::btree_map(
                prop_oneof![
                    Just("units".to_string()),
                    Just("shelf".to_string()),
                    Just("depth".to_string()),
                    Just("width".to_string()),
                    Just("object_radius".to_string()),
                    Just("target".to_string()),
                    Just("obstacles".to_string()),
                    Just("arm".to_string()),
                    "[a-z]{1,8}"
                ],
                inner,
                0..8
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// Scenes that are almost valid: the good one with a few fields replaced.
fn near_scene() -> impl Strategy<Value = Value> {
    (
        json_value(),
        json_value(),
        prop::sample::select(vec![
            "units",
            "shelf",
            "object_radius",
            "target",
            "obstacles",
            "arm",
            "name",
        ]),
    )
        .prop_map(|(v, w, key)| {
            let mut s = json!({
                "units": "m", "shelf": {"depth": 0.6, "width": 0.6}, "object_radius": 0.03,
                "target": [0.5, 0.3], "obstacles": [[0.1, 0.1], [0.2, 0.2]]
            });
            s[key] = v;
            if let Some(o) = s["obstacles"].as_array_mut() {
                o.push(w);
            }
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        let _ = parse_scene(&bytes, Path::new("fuzz.json"));
        let _ = parse_points_csv(&bytes, Path::new("fuzz.csv"));
    }

    #[test]
    fn arbitrary_json_never_panics(v in json_value()) {
        let text = serde_json::to_vec(&v).unwrap();
        let _ = parse_scene(&text, Path::new("fuzz.json"));
    }

    #[test]
    fn near_valid_scenes_are_either_refused_or_analysable(v in near_scene()) {
        let text = serde_json::to_vec(&v).unwrap();
        match parse_scene(&text, Path::new("fuzz.json")) {
            Err(e) => prop_assert!(e.to_string().starts_with("fuzz.json: ")),
            Ok(s) => {
                let cfg = s.config();
                let an = phpush::analysis::Analysis::new(&s, &cfg, &Default::default());
                let _ = an.pushes(&s, &cfg);
            }
        }
    }
}

/// Valid scenes of odd shapes: tiny to large shelves and radii, obstacles
/// anywhere (overlapping ones dropped), the arm as wide as the shelf allows.
fn odd_scene() -> impl Strategy<Value = Value> {
    (
        0.05f64..3.0,
        0.05f64..3.0,
        0.002f64..0.08,
        0.002f64..0.06,
        prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 0..40),
        (0.0f64..1.0, 0.0f64..1.0),
    )
        .prop_map(|(depth, width, r, arm, spots, t)| {
            let r = r.min(depth / 4.0).min(width / 4.0);
            let at = |(u, v): (f64, f64)| [r + u * (depth - 2.0 * r), r + v * (width - 2.0 * r)];
            let target = at(t);
            let mut obstacles: Vec<[f64; 2]> = Vec::new();
            for p in spots.into_iter().map(at) {
                let clear = |q: &[f64; 2]| {
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() > 2.0 * r + 1e-6
                };
                if clear(&target) && obstacles.iter().all(clear) {
                    obstacles.push(p);
                }
            }
            json!({
                "units": "m", "shelf": {"depth": depth, "width": width}, "object_radius": r,
                "target": target, "obstacles": obstacles,
                "arm": {"radius": arm, "gripper_width": 0.018, "speed": 0.1}
            })
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Every planner, planned on the exact CPU copy of the kernel and executed
    /// on rapier, returns a finite plan with a status or a clear error.
    #[test]
    fn odd_valid_scenes_plan_and_execute_without_panics(v in odd_scene()) {
        use phpush::planner::{Budget, PlanSettings, planner_by_name, planner_names};
        let text = serde_json::to_vec(&v).unwrap();
        let s = match parse_scene(&text, Path::new("odd.json")) {
            Ok(s) => s,
            Err(e) => {
                prop_assert!(e.to_string().starts_with("odd.json: "));
                return Ok(());
            }
        };
        let mut settings = PlanSettings {
            budget: Budget { time: std::time::Duration::from_secs(2), max_nodes: 40, max_depth: 4 },
            ..PlanSettings::default()
        };
        // A short PHIM search still takes every path of its code.
        settings.phim.iterations = 8;
        settings.phim.patience = 2;
        let sim = phpush::sim::QuasiStaticSim::default();
        for name in planner_names() {
            let plan = planner_by_name(name).unwrap().plan(&s, &sim, &settings).unwrap();
            for a in &plan.actions {
                prop_assert!(a.waypoints.iter().all(|p| p.is_finite()), "{name}");
            }
            let exec = phpush::execute::execute(
                &s,
                &plan.actions,
                &phpush::sim::RapierSim::default(),
                &Default::default(),
            );
            prop_assert!(exec.execution_time.is_finite(), "{name}");
        }
    }
}
