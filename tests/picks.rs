//! Picks: the geometry of the lane, the held cylinder in every physics,
//! the removed obstacle everywhere after, and the planners that pick.
use crate::common;

#[cfg(feature = "cli")]
use common::phpush;
use common::scene;
use glam::DVec2;
use phpush::geometry::pick::{NoPick, plan_pick};
use phpush::planner::{Action, OoaPick, PlanSettings, Planner, Primitive, Status, planner_by_name};
use phpush::region::path_region;
use phpush::scene::{Config, Scene, Tool};
use phpush::sim::{Evaluator, Job, Outcome, QuasiStaticSim, Rapier3dSim, RapierSim};

/// A cylinder whose surface is 1 cm off the S wall.
fn wall_blocker(tool: Tool) -> Scene {
    let mut s = scene([0.5, 0.3], &[[0.3, 0.04]]);
    s.arm.tool = tool;
    s
}

/// A bundled scene with `tool`.
fn bundled(file: &str, tool: Tool) -> Scene {
    let mut s = phpush::scene::load_scene(std::path::Path::new(file)).expect("a bundled scene");
    s.arm.tool = tool;
    s
}

/// random-029: the target by the S wall behind two cylinders, the nearer
/// 2.1 cm off that wall, which `phis+` does not clear by pushing.
fn unpushable(tool: Tool) -> Scene {
    bundled("scenes/random/random-029.json", tool)
}

/// A free cylinder in the middle of the shelf, and its pick.
fn free_pick() -> (Scene, Action) {
    let s = scene([0.5, 0.3], &[[0.3, 0.3], [0.3, 0.5]]);
    let pick = plan_pick(&s, &s.config(), 0).expect("a free cylinder");
    (s, Action::from_pick(pick))
}

/// The three physics a pick runs on besides the kernel (which hands picks
/// to its CPU copy).
fn each_physics(job: &Job) -> Vec<(&'static str, Outcome)> {
    vec![
        ("rapier2d", RapierSim::default().rollout(job)),
        ("kernel's CPU copy", QuasiStaticSim::default().rollout(job)),
        ("rapier3d", Rapier3dSim::default().replay(job)),
    ]
}

#[test]
fn a_picked_cylinder_leaves_the_shelf_and_the_configuration_in_every_physics() {
    let (s, a) = free_pick();
    let start = s.config();
    for (name, out) in each_physics(&a.job(&s, &start)) {
        assert_eq!(out.end.removed, vec![0], "{name}: {out:?}");
        assert!(
            !out.missed_grasp && out.failure().is_none(),
            "{name}: {out:?}"
        );
        assert_eq!(
            out.end.obstacles[0],
            DVec2::from(s.arm.place_point()),
            "{name}"
        );
        let other = out.end.obstacles[1].distance(start.obstacles[1]);
        assert!(other < 1e-3, "{name}: the other cylinder moved {other} m");
        assert!(out.end.target.distance(start.target) < 1e-3, "{name}");
    }
}

#[test]
fn a_tool_that_closes_beside_the_cylinder_takes_nothing() {
    let (s, a) = free_pick();
    // The cylinder 2.5 cm across the lane from where the pick was planned:
    // past the gripper's 2 cm of play, and clear of the arm's way in.
    let mut start = s.config();
    start.obstacles[0].y += 0.025;
    for (name, out) in each_physics(&a.job(&s, &start)) {
        assert!(out.missed_grasp, "{name}: {out:?}");
        assert!(
            out.end.removed.is_empty() && out.end.is_present(0),
            "{name}"
        );
    }
}

/// Told of noise, a suction pick reaches past the face it sees, so one a
/// little further than seen is still taken in every physics, where the
/// pick planned on the face as seen closes on air; a gripper's fingers
/// reach that far as they are, and its pick does not change.
#[test]
fn told_of_noise_a_suction_pick_reaches_past_the_face_it_sees() {
    use phpush::geometry::pick::plan_pick_with;
    let noise = phpush::uncertainty::Uncertainty::new(0.005, 0.005).unwrap();
    let m = phpush::planner::pick_margins(&noise);
    let exact = phpush::planner::pick_margins(&Default::default());
    assert_eq!(exact, Default::default());
    for tool in [Tool::Suction, Tool::Gripper] {
        let mut s = scene([0.5, 0.3], &[[0.3, 0.3]]);
        s.arm.tool = tool;
        let seen = s.config();
        let plain = plan_pick(&s, &seen, 0).unwrap();
        let told = plan_pick_with(&s, &seen, 0, m).unwrap();
        // The cylinder 1.2 cm further along the lane than seen: past the
        // cup's 1.1 cm, within two deviations of 7.1 mm.
        let mut truth = seen.clone();
        truth.obstacles[0] += plain.heading * 0.012;
        let taken = |p: &phpush::geometry::pick::Pick| {
            let a = Action::from_pick(p.clone());
            each_physics(&a.job(&s, &truth))
                .into_iter()
                .map(|(name, out)| (name, out.end.removed == vec![0]))
                .collect::<Vec<_>>()
        };
        match tool {
            Tool::Suction => {
                let deeper = (told.waypoints[1] - plain.waypoints[1]).dot(plain.heading);
                assert!(deeper > 0.003 && deeper <= 0.006 + 1e-9, "{deeper} m");
                assert!(taken(&told).iter().all(|t| t.1), "{:?}", taken(&told));
                assert!(taken(&plain).iter().all(|t| !t.1), "{:?}", taken(&plain));
            }
            Tool::Gripper => {
                assert_eq!(told.waypoints, plain.waypoints);
                assert!(taken(&plain).iter().all(|t| t.1), "{:?}", taken(&plain));
            }
        }
    }
}

#[test]
fn what_the_arm_meets_on_its_way_to_a_pick_is_pushed() {
    let (s, a) = free_pick();
    // A cylinder put in the lane after the pick was planned.
    let mut start = s.config();
    start.obstacles[1] = DVec2::new(0.15, 0.31);
    for (name, out) in each_physics(&a.job(&s, &start)) {
        assert!(out.moved.contains(&1), "{name}: {out:?}");
    }
}

#[test]
fn a_gripper_cannot_pick_a_cylinder_a_centimetre_off_the_wall_and_suction_can() {
    let s = wall_blocker(Tool::Gripper);
    match plan_pick(&s, &s.config(), 0) {
        Err(NoPick::NoRoom { south, .. }) => assert!((south - 0.01).abs() < 1e-9, "{south}"),
        other => panic!("{other:?}"),
    }
    let s = wall_blocker(Tool::Suction);
    let a = Action::from_pick(plan_pick(&s, &s.config(), 0).expect("by its face"));
    let out = Rapier3dSim::default().replay(&a.job(&s, &s.config()));
    assert_eq!(out.end.removed, vec![0], "{out:?}");
    assert!(out.failure().is_none(), "{out:?}");
}

/// A cylinder resting against the S wall, in it by 0.3 mm as contacts
/// leave one, is drawn out along the wall without touching it; carried 2 mm
/// further towards the wall on its way out, it cuts in.
#[test]
fn a_cylinder_drawn_out_along_a_wall_does_not_touch_it_and_one_carried_into_it_does() {
    let mut s = scene([0.5, 0.3], &[[0.3, 0.0297]]);
    s.arm.tool = Tool::Suction;
    let start = s.config();
    let a = Action::from_pick(plan_pick(&s, &start, 0).expect("by its face"));
    let g = a.grasp.expect("a pick closes its tool");
    let held = start.obstacles[0] - a.waypoints[g.at];
    let judged = |a: &Action| Outcome::from_run(&a.job(&s, &start), start.clone(), 0, Some(held));
    let out = judged(&a);
    assert!(!out.arm_hit_wall && out.failure().is_none(), "{out:?}");
    let mut into = a.clone();
    let sideways = into.waypoints[g.at] + DVec2::new(-0.05, -0.002);
    into.waypoints.insert(g.at + 1, sideways);
    let out = judged(&into);
    assert!(out.arm_hit_wall, "{out:?}");
}

#[test]
fn a_removed_obstacle_is_out_of_the_path_region_and_the_physics() {
    let s = scene([0.5, 0.3], &[[0.3, 0.3]]);
    let mut c = s.config();
    assert_eq!(path_region(&s, &c).obstacles, vec![0]);
    c.remove(0, DVec2::new(0.3, 0.3));
    assert!(
        path_region(&s, &c).obstacles.is_empty(),
        "skipped where it stands"
    );
    assert!(phpush::reach::is_goal(&s, &c));
    // The arm sweeps through where it stood: nothing is there to push.
    let path = [
        DVec2::new(-0.05, 0.3),
        DVec2::new(0.35, 0.3),
        DVec2::new(-0.05, 0.3),
    ];
    let job = Job {
        scene: &s,
        start: &c,
        path: &path,
        heading: DVec2::X,
        physics: phpush::sim::PhysicsDraw::NOMINAL,
        grasp: None,
    };
    for (name, out) in each_physics(&job) {
        assert!(
            out.moved.is_empty() && out.failure().is_none(),
            "{name}: {out:?}"
        );
        assert_eq!(out.end.removed, vec![0], "{name}");
    }
}

/// The settings of `--primitives push`: the mixed planners kept to pushes.
fn pushes_only() -> PlanSettings {
    PlanSettings {
        picks: false,
        ..PlanSettings::default()
    }
}

/// The mixed planners mix by default (docs/design.md, "Planners").
#[test]
fn ooa_pick_picks_what_no_sweep_clears_and_phis_plus_mixes_picks_in_where_they_pay() {
    let s = unpushable(Tool::Suction);
    let sim = RapierSim::default();
    let mixed = PlanSettings::default();
    let pushes = planner_by_name("phis+")
        .unwrap()
        .plan(&s, &sim, &pushes_only())
        .unwrap();
    let ooa = planner_by_name("ooa-pick")
        .unwrap()
        .plan(&s, &sim, &mixed)
        .unwrap();
    assert_eq!(ooa.status, Status::Solved);
    assert!(ooa.actions.iter().all(|a| a.primitive == Primitive::Pick));
    let plus = planner_by_name("phis+")
        .unwrap()
        .plan(&s, &sim, &mixed)
        .unwrap();
    assert_ne!(pushes.status, Status::Solved);
    assert_eq!(plus.status, Status::Solved);
    assert!(plus.actions.iter().any(|a| a.primitive == Primitive::Pick));
    // Where a sweep clears the way, a pick's two grasp times do not pay.
    let easy = scene([0.5, 0.3], &[[0.3, 0.3]]);
    let with = planner_by_name("phis+")
        .unwrap()
        .plan(&easy, &sim, &mixed)
        .unwrap();
    let without = planner_by_name("phis+")
        .unwrap()
        .plan(&easy, &sim, &pushes_only())
        .unwrap();
    assert_eq!(with.actions, without.actions);
}

/// A pick pays only where it costs less: where a sweep meets the rule, a
/// plan that picks and clears by the clearance but takes longer neither
/// beats it nor sends the search deeper for a goal of more pushes.
#[test]
fn a_pick_that_costs_more_than_a_sweep_meeting_the_rule_is_not_taken() {
    let sim = RapierSim::default();
    let (pushes, mixed) = (pushes_only(), PlanSettings::default());
    let phis = planner_by_name("phis+").unwrap();
    // Held-out random-014 (`phpush gen --kind random --seed 777`): one sweep
    // meets the rule, and a plan that picks first opened the way to one of
    // three pushes with the clearance, 13 s longer.
    let mut held_out = phpush::generate::generate_suite(phpush::generate::Kind::Random, 14, 777);
    let mut s = held_out.swap_remove(13);
    s.arm.tool = Tool::Suction;
    let alone = phis.plan(&s, &sim, &pushes).unwrap();
    let with = phis.plan(&s, &sim, &mixed).unwrap();
    assert_eq!(alone.status, Status::Solved);
    assert_eq!(with.actions, alone.actions);
    // dense-005 past its first plan, as after a failed 3D check: one
    // short sweep meets the rule, where a pick and a sweep take 13 s more.
    let d = bundled("scenes/dense/dense-005.json", Tool::Suction);
    let first = phis.plan(&d, &sim, &mixed).unwrap();
    let past = [first.actions];
    let next = |settings| phis.plan_past(&d, &sim, settings, &past).unwrap().unwrap();
    let (alone, with) = (next(&pushes), next(&mixed));
    assert_eq!(alone.status, Status::Solved);
    assert_eq!(with.actions, alone.actions);
    assert!(with.actions.iter().all(|a| a.primitive != Primitive::Pick));
}

/// random-086 with suction: every plan mixed `phis+` checks leaves a
/// cylinder in Π(X) in 3D; the check then tries picking every blocker, and
/// that passes.
#[test]
fn a_mixed_planner_whose_plans_all_fail_in_3d_picks_every_blocker_last() {
    let s = bundled("scenes/random/random-086.json", Tool::Suction);
    let (sim, eval) = (RapierSim::default(), Rapier3dSim::default());
    let mixed = PlanSettings::default();
    let phis = planner_by_name("phis+").unwrap();
    let check = |settings: &PlanSettings| {
        let first = phis.plan(&s, &sim, settings).unwrap();
        let params = phpush::planner::verify::VerifyParams::default();
        phpush::planner::verify::verified(phis.as_ref(), &s, &sim, settings, first, &eval, &params)
            .unwrap()
    };
    // Without picks the same checks find nothing that passes.
    let pushes = check(&pushes_only());
    assert_eq!(pushes.probability_3d, Some(0.0));
    let plan = check(&mixed);
    let every = OoaPick.plan(&s, &sim, &mixed).unwrap();
    assert_eq!(plan.probability_3d, Some(1.0));
    assert_eq!(plan.status, Status::Solved);
    assert_eq!(plan.actions, every.actions);
    assert!(plan.actions.iter().all(|a| a.primitive == Primitive::Pick));
}

/// dense-049 with suction: no blocker of Π(X) has a lane in, so picks of
/// blockers alone give nothing; the cylinder in a blocker's straight lane
/// is a candidate, and with it mixed `phis+` clears the way, where pushing
/// alone finds no plan.
#[test]
fn a_cylinder_in_a_blockers_lane_is_picked_to_open_it() {
    use phpush::analysis::{Analysis, TopologyParams};
    use phpush::geometry::pick::in_the_lane;
    // In a toy shelf: the cylinder in front, not the one beside the lane.
    let mut toy = scene([0.5, 0.3], &[[0.3, 0.3], [0.15, 0.31], [0.15, 0.45]]);
    toy.arm.tool = Tool::Suction;
    assert_eq!(in_the_lane(&toy, &toy.config(), 0), vec![1]);
    let s = bundled("scenes/dense/dense-049.json", Tool::Suction);
    let start = s.config();
    let an = Analysis::new(&s, &start, &TopologyParams::default());
    assert!(
        an.blockers
            .iter()
            .all(|&i| plan_pick(&s, &start, i) == Err(NoPick::NoLane))
    );
    let picks = phpush::planner::pick_actions(&s, &start, &an, &Default::default());
    assert!(!picks.is_empty());
    for a in &picks {
        let j = a.objects[0];
        assert!(!an.blockers.contains(&j), "{j} is a blocker");
        assert!(
            an.blockers
                .iter()
                .any(|&i| in_the_lane(&s, &start, i).contains(&j))
        );
    }
    let sim = RapierSim::default();
    let mixed = PlanSettings::default();
    let phis = planner_by_name("phis+").unwrap();
    let pushes = phis.plan(&s, &sim, &pushes_only()).unwrap();
    let plan = phis.plan(&s, &sim, &mixed).unwrap();
    assert_ne!(pushes.status, Status::Solved);
    assert_eq!(plan.status, Status::Solved);
    assert!(plan.actions.iter().any(|a| a.primitive == Primitive::Pick));
    // `ooa-pick` clears such a lane first too, where it once gave up.
    let ooa = OoaPick.plan(&s, &sim, &mixed).unwrap();
    assert_eq!(ooa.status, Status::Solved);
    assert!(!an.blockers.contains(&ooa.actions[0].objects[0]));
}

#[test]
fn a_pick_costs_its_path_and_two_grasp_times() {
    let (s, a) = free_pick();
    let home = phpush::reach::home(&s);
    let path = a.path_length(home);
    let cost = a.cost(home, &s.arm);
    let extra = (cost - path) / s.arm.speed;
    assert!((extra - 2.0 * s.arm.grasp_time).abs() < 1e-9, "{extra} s");
}

/// `phpush solve` of random-029 with `ooa-pick` on rapier2d and `extra`.
#[cfg(feature = "cli")]
fn solve_unpushable(extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "solve",
        "scenes/random/random-029.json",
        "--planner",
        "ooa-pick",
        "--backend",
        "cpu",
        "--json",
    ];
    args.extend_from_slice(extra);
    phpush(&args)
}

/// `phis+` picks unless told `--primitives push`, and its line says which.
#[cfg(feature = "cli")]
#[test]
fn the_cli_mixes_by_default_and_primitives_push_keeps_to_pushes() {
    let solve = |extra: &[&str]| {
        let mut args = vec![
            "solve",
            "scenes/random/random-029.json",
            "--backend",
            "cpu",
            "--tool",
            "suction",
            "--verify",
            "none",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = phpush(&args);
        let d: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (o.status.code(), d)
    };
    let (code, mixed) = solve(&[]);
    assert_eq!(code, Some(0), "{mixed}");
    let picked = |d: &serde_json::Value| {
        d["actions"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a["primitive"] == "pick")
    };
    assert!(picked(&mixed), "{mixed}");
    assert_eq!(mixed["run"]["settings"]["primitives"], "push,pick");
    let (code, pushes) = solve(&["--primitives", "push"]);
    assert_eq!(code, Some(1), "{pushes}");
    assert!(!picked(&pushes), "{pushes}");
    assert!(pushes["run"]["settings"].get("primitives").is_none());
}

#[cfg(feature = "cli")]
#[test]
fn the_cli_picks_with_the_tool_asked_for_and_records_the_removal() {
    let o = solve_unpushable(&["--tool", "suction"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let pick = &d["actions"][0];
    assert_eq!(pick["primitive"], "pick");
    let object = &pick["grasp"]["object"];
    assert_eq!(pick["objects"], serde_json::json!([object]));
    assert_eq!(pick["state_after"]["removed"], serde_json::json!([object]));
    assert!(d["success"].as_bool().unwrap(), "{d}");
    // The gripper has no room: the baseline finds nothing to pick.
    assert_eq!(solve_unpushable(&[]).status.code(), Some(1));
    // Picks only, without pushes, is not a planner here.
    let o = solve_unpushable(&["--primitives", "pick"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--primitives"));
}

#[cfg(feature = "cli")]
#[test]
fn a_place_on_the_shelf_is_refused_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad_place.json");
    let mut v = serde_json::to_value(scene([0.5, 0.3], &[[0.3, 0.3]])).unwrap();
    v["arm"] = serde_json::json!({"place": [0.2, 0.2]});
    std::fs::write(&file, v.to_string()).unwrap();
    let o = phpush(&["inspect", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad_place.json") && err.contains("arm.place [0.2, 0.2] is on the shelf"),
        "{err}"
    );
}

/// Every field of the arm, each set off its default, is a key a scene file
/// may hold, and it reads back as written.
#[test]
fn every_arm_field_is_a_scene_key_and_reads_back() {
    let mut s = scene([0.5, 0.3], &[[0.3, 0.3]]);
    s.arm = phpush::scene::Arm {
        radius: 0.035,
        gripper_width: 0.02,
        speed: 0.2,
        push_height: Some(0.04),
        max_force: 30.0,
        tool: Tool::Suction,
        gripper_aperture: 0.12,
        grasp_time: 1.5,
        place: Some([-0.2, 0.3]),
    };
    let text = serde_json::to_vec(&s).unwrap();
    let back = phpush::scene::parse_scene(&text, std::path::Path::new("arm.json"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back.arm, s.arm);
}

/// The configuration type keeps removed obstacles out of its comparisons.
#[test]
fn removed_obstacles_are_not_compared() {
    let mut a = Config::new(DVec2::new(0.5, 0.3), vec![DVec2::new(0.3, 0.3)]);
    let mut b = a.clone();
    a.remove(0, DVec2::new(-0.15, -0.1));
    b.remove(0, DVec2::new(-0.3, -0.3));
    assert_eq!(a.furthest_from(&b), 0.0);
    assert!(a.present().next().is_none());
}

#[cfg(feature = "cli")]
#[test]
fn an_exported_pick_pauses_for_its_tool_and_names_its_events() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("pick.json");
    let o = solve_unpushable(&["--tool", "suction"]);
    assert!(o.status.success());
    std::fs::write(&plan, &o.stdout).unwrap();
    let d: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let pose = "--shelf-pose=1,0,0.7,0";
    let csv = phpush(&["export", plan.to_str().unwrap(), pose, "--rate", "10"]);
    assert!(
        csv.status.success(),
        "{}",
        String::from_utf8_lossy(&csv.stderr)
    );
    let text = String::from_utf8(csv.stdout).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let t = |r: &Vec<&str>| r[0].parse::<f64>().unwrap();
    let picks = d["actions"].as_array().unwrap().len();
    for (event, n) in [("suction_on", picks), ("suction_off", picks)] {
        let at: Vec<usize> = (0..rows.len()).filter(|&k| rows[k][6] == event).collect();
        assert_eq!(at.len(), n, "{event}");
        for k in at {
            // The arm stands still for the grasp time, then goes on.
            let (a, b) = (&rows[k], &rows[k + 1]);
            assert_eq!((a[1], a[2]), (b[1], b[2]), "{event} at row {k}");
            assert!(
                (t(b) - t(a) - 2.0).abs() < 1e-9,
                "{event}: {} s",
                t(b) - t(a)
            );
        }
    }
    let exec = d["execution_time_s"].as_f64().unwrap();
    let last = t(rows.last().unwrap());
    assert!((last - exec).abs() < 1e-9, "{last} vs {exec}");
}

#[cfg(all(feature = "render", feature = "cli"))]
#[test]
fn a_picture_names_each_pick_and_leaves_the_picked_cylinder_out_after_it() {
    let o = solve_unpushable(&["--tool", "suction"]);
    assert!(o.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let object = doc["actions"][0]["grasp"]["object"].as_u64().unwrap();
    let picture = phpush::render::PlanPicture::from_solve_json(&doc).unwrap();
    assert_eq!(picture.picks[0], Some(object as usize));
    assert!(!picture.states[0].is_present(object as usize));
    let s = unpushable(Tool::Suction);
    let svg = phpush::render::render_scene(&s, None, Some(&picture)).unwrap();
    assert!(
        svg.contains(&format!("pick 1 (obstacle {object})")),
        "the legend"
    );
    assert!(svg.contains("after pick 1"), "the thumbnail's title");
}

#[cfg(feature = "cli")]
#[test]
fn inspect_says_which_blockers_each_tool_can_pick_and_the_room_beside_them() {
    let doc = |tool: &str| -> serde_json::Value {
        let o = phpush(&[
            "inspect",
            "scenes/random/random-003.json",
            "--tool",
            tool,
            "--json",
        ]);
        assert!(o.status.success());
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let gripper = doc("gripper");
    let picks = gripper["picks"].as_array().unwrap();
    assert_eq!(
        picks.len(),
        gripper["path_region"]["obstacles"]
            .as_array()
            .unwrap()
            .len()
    );
    assert!(picks.iter().all(|p| p["refused"].is_string()), "{picks:?}");
    let tight = picks
        .iter()
        .find(|p| p["refused"].as_str().unwrap().contains("no room"));
    let room = tight.expect("one lacks room")["room"][0].as_f64().unwrap();
    assert!(room < 0.018 + 0.005, "{room}");
    let suction = doc("suction");
    assert!(
        suction["picks"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p["lane_deg"].is_number())
    );
}

#[test]
fn told_of_actuation_noise_a_pick_keeps_its_lane_off_the_wall_as_sweeps_do() {
    use phpush::analysis::{Analysis, TopologyParams};
    // random-003: the target against the S wall behind a cylinder whose
    // surface is 1.5 cm off it.
    let s = bundled("scenes/random/random-003.json", Tool::Suction);
    let c = s.config();
    let an = Analysis::new(&s, &c, &TopologyParams::default());
    let clearance = |noise: &phpush::uncertainty::Uncertainty| {
        phpush::planner::pick_actions(&s, &c, &an, noise)
            .iter()
            .map(|a| phpush::walls::path_clearance(&s, &a.waypoints, a.heading))
            .fold(f64::INFINITY, f64::min)
    };
    let blind = clearance(&Default::default());
    let noise = phpush::uncertainty::Uncertainty::new(0.005, 0.005).unwrap();
    let told = clearance(&noise);
    // 1 mm and three deviations of 5 mm.
    assert!(blind < 0.016, "{blind}");
    assert!(told >= 0.016 - 1e-9, "{told}");
}
