//! The exported trajectory: back in the shelf frame it passes through every
//! waypoint of the plan, it never outruns the arm, and it lasts as long as
//! the execution the plan was timed by.
// The tests that drive the binary need the `cli` feature; without it their
// helpers and imports are unused.
#![cfg_attr(not(feature = "cli"), allow(unused))]
use crate::common;
use common::phpush;

use glam::DVec2;
use phpush::execute::{ExecuteParams, execute};
use phpush::export::{PlannedPush, ShelfPose, episode_legs, trajectory};
use phpush::planner::{PlanSettings, planner_by_name};
use phpush::reach::reach_path;
use phpush::scene::{Scene, load_scene};
use phpush::sim::{Rapier3dSim, RapierSim};

/// The Papallas shelf's pose from their models, with a made-up height and a
/// quarter turn, so a wrong rotation cannot pass.
const POSE: ShelfPose = ShelfPose {
    x: 1.193,
    y: -0.339,
    z: 0.7,
    yaw: std::f64::consts::FRAC_PI_2,
};

fn scenes() -> Vec<Scene> {
    [
        "fig1/fig1",
        "papallas/s1",
        "papallas/s4",
        "random/random-007",
    ]
    .iter()
    .map(|n| load_scene(format!("scenes/{n}.json").as_ref()).unwrap())
    .collect()
}

#[test]
fn the_trajectory_replays_the_plan_at_the_arm_speed() {
    for s in scenes() {
        let plan = planner_by_name("phis+")
            .unwrap()
            .plan(&s, &RapierSim::default(), &PlanSettings::default())
            .unwrap();
        assert!(!plan.actions.is_empty(), "{}", s.name);
        let exec = execute(
            &s,
            &plan.actions,
            &Rapier3dSim::default(),
            &ExecuteParams::default(),
        );
        let pushes: Vec<PlannedPush> = plan
            .actions
            .iter()
            .map(|a| PlannedPush {
                waypoints: a.waypoints.clone(),
                heading: Some(a.heading),
                grasp: a.grasp,
            })
            .collect();
        let legs = episode_legs(&s, &pushes, &exec.states);
        let t = trajectory(&s, &legs, POSE, 50.0).unwrap();

        // Every waypoint, in order: home, each push's, the reach's.
        let end = exec.states.last().cloned().unwrap_or_else(|| s.config());
        let mut want: Vec<DVec2> = vec![reach_path(&s, &s.config())[0]];
        for a in &plan.actions {
            want.extend(&a.waypoints);
        }
        want.extend(reach_path(&s, &end));
        want.dedup_by(|a, b| a.distance(*b) < 1e-12);
        let got: Vec<DVec2> = t
            .samples
            .iter()
            .filter(|p| p.waypoint)
            .map(|p| POSE.to_shelf(DVec2::new(p.x, p.y)))
            .collect();
        assert_eq!(got.len(), want.len(), "{}", s.name);
        for (g, w) in got.iter().zip(&want) {
            assert!(g.distance(*w) < 1e-9, "{}: {g} vs {w}", s.name);
        }

        // Never faster than the arm, time strictly increasing, at push height.
        let z = POSE.z + s.arm.push_height_for(s.object_height);
        for pair in t.samples.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let dt = b.t - a.t;
            assert!(dt > 0.0, "{}: time goes back at {}", s.name, a.t);
            let v = DVec2::new(b.x - a.x, b.y - a.y).length() / dt;
            assert!(v <= s.arm.speed * (1.0 + 1e-9), "{}: {v} m/s", s.name);
            assert!(dt <= 1.0 / 50.0 + 1e-12, "{}: a gap of {dt} s", s.name);
        }
        assert!(t.samples.iter().all(|p| (p.z - z).abs() < 1e-12));
        assert!(
            (t.duration_s - exec.execution_time).abs() < 1e-9,
            "{}",
            s.name
        );
    }
}

#[cfg(feature = "cli")]
#[test]
fn export_writes_csv_and_json_and_refuses_what_it_cannot_export() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("export");
    std::fs::create_dir_all(&dir).unwrap();
    let plan = dir.join("plan.json");
    let solved = common::write_fig1_plan(&plan);
    let p = plan.to_str().unwrap();
    let pose = "--shelf-pose=1.193,-0.339,0.7,0";

    let csv = phpush(&["export", p, pose, "--rate", "20"]);
    assert!(
        csv.status.success(),
        "{}",
        String::from_utf8_lossy(&csv.stderr)
    );
    let text = String::from_utf8(csv.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x,y,z,yaw,waypoint,tool"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').take(6).map(|v| v.parse().unwrap()).collect())
        .collect();
    let doc: serde_json::Value = serde_json::from_slice(&solved).unwrap();
    let last = rows.last().unwrap();
    let exec_time = doc["execution_time_s"].as_f64().unwrap();
    assert!(
        (last[0] - exec_time).abs() < 1e-9,
        "{} vs {exec_time}",
        last[0]
    );

    let json = phpush(&["export", p, pose, "--format", "json"]);
    let j: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert!(
        j["samples"].as_array().unwrap().len() > rows.len(),
        "100 Hz beats 20 Hz"
    );
    assert_eq!(j["speed"], 0.1);

    let refuse = |args: &[&str], want: &str| {
        let o = phpush(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "wanted '{want}' in {err}");
    };
    refuse(&["export", p, "--shelf-pose", "1,2"], "is not X,Y,Z,YAW");
    refuse(&["export", p, pose, "--rate", "0"], "rate must be");
    refuse(
        &["export", p, pose, "--scene", "scenes/papallas/s1.json"],
        "another scene",
    );
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"rows\": []}").unwrap();
    refuse(&["export", bad.to_str().unwrap(), pose], "bad.json");
}

/// The fig1 plan's document with `edit` applied, saved as `name`.
fn edited_plan(dir: &std::path::Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> String {
    let plan = dir.join("plan.json");
    let mut doc: serde_json::Value =
        serde_json::from_slice(&common::write_fig1_plan(&plan)).unwrap();
    edit(&mut doc);
    let p = dir.join(name);
    std::fs::write(&p, doc.to_string()).unwrap();
    p.to_str().unwrap().to_string()
}

#[cfg(feature = "cli")]
#[test]
fn export_refuses_plans_no_arm_can_drive_and_a_failed_one_unless_asked() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("export-checks");
    std::fs::create_dir_all(&dir).unwrap();
    let pose = "--shelf-pose=1,0,0.7,0";
    let refuse = |plan: &str, extra: &[&str], want: &str| {
        let mut args = vec!["export", plan, pose];
        args.extend_from_slice(extra);
        let o = phpush(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "wanted '{want}' in {err}");
    };
    let far = edited_plan(&dir, "far.json", |d| {
        d["actions"][0]["waypoints"][1][0] = 1e308.into()
    });
    refuse(&far, &[], "(1e308, ");
    // Past the N wall inside the shelf (beside the open edge there is none).
    let wall = edited_plan(&dir, "wall.json", |d| {
        d["actions"][0]["waypoints"][2][1] = 0.7.into()
    });
    refuse(&wall, &[], "the arm would pass through a wall");
    let flat = edited_plan(&dir, "flat.json", |d| {
        d["actions"][0]["heading"] = serde_json::json!([0.0, 0.0])
    });
    refuse(
        &flat,
        &[],
        "action 0: the heading (0, 0) is not a unit vector",
    );
    let o = phpush(&["export", &far, "--shelf-pose=1,0,0.7,1e300"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("its yaw within"));
    let failed = edited_plan(&dir, "failed.json", |d| d["success"] = false.into());
    refuse(&failed, &[], "--allow-failed");
    let o = phpush(&["export", &failed, pose, "--allow-failed"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The yaw comes wrapped into (−π, π].
    let turned = phpush(&[
        "export",
        &failed,
        "--allow-failed",
        "--shelf-pose=1,0,0.7,7",
    ]);
    let text = String::from_utf8(turned.stdout).unwrap();
    for row in text.lines().skip(1) {
        let yaw: f64 = row.split(',').nth(4).unwrap().parse().unwrap();
        assert!(
            yaw > -std::f64::consts::PI && yaw <= std::f64::consts::PI,
            "{yaw}"
        );
    }
}

#[cfg(all(feature = "cli", target_os = "linux"))]
#[test]
fn no_input_takes_export_or_inspect_past_a_gigabyte() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("export-memory");
    std::fs::create_dir_all(&dir).unwrap();
    // 60 MB of obstacles, a plan with a waypoint at 1e308, and /dev/zero.
    let big = dir.join("big.json");
    let mut text = String::from(
        "{\"shelf\": {\"depth\": 1, \"width\": 1}, \"object_radius\": 0.01, \"object_height\": 0.1, \"target\": [0.5, 0.5], \"obstacles\": [",
    );
    while text.len() < 60_000_000 {
        text += "[0.1, 0.1], ";
    }
    text += "[0.1, 0.1]]}";
    std::fs::write(&big, text).unwrap();
    let far = edited_plan(&dir, "far.json", |d| {
        d["actions"][0]["waypoints"][1][0] = 1e308.into()
    });
    let bin = env!("CARGO_BIN_EXE_phpush");
    let cases: [&[&str]; 4] = [
        &["inspect", "/dev/zero"],
        &["inspect", big.to_str().unwrap()],
        &["export", &far, "--shelf-pose=1,0,0.7,0", "--rate", "10000"],
        &["h0", "/dev/zero"],
    ];
    for args in cases {
        // Under a 1 GiB address-space limit an allocation past it aborts
        // the process (not exit 2).
        let o = std::process::Command::new("bash")
            .arg("-c")
            .arg("ulimit -v 1048576; exec \"$0\" \"$@\"")
            .arg(bin)
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("phpush: error:"), "{args:?}: {err}");
    }
}
