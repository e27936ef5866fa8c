//! Algorithm 3: the direction rule, the waypoints of docs/design.md, and on every scene of
//! the suite that no sweep puts the arm capsule into a wall (checked with parry2d).
use crate::common;

use common::scene;
use glam::{DVec2, Vec2};
use parry2d::math::Pose;
use parry2d::query::{self, ShapeCastOptions};
use parry2d::shape::{Capsule, Cuboid};
use phpush::analysis::{Analysis, TopologyParams};
use phpush::push::{Direction, paper_push};
use phpush::region::path_region;
use phpush::scene::{Scene, load_scene, scene_files};
use phpush::walls::{WALL_CLEARANCE, arm_clearance, arm_segment};

fn push_of(s: &Scene) -> phpush::push::Push {
    let cfg = s.config();
    let region = path_region(s, &cfg);
    paper_push(s, &cfg, &region, None).expect("a blocker")
}

#[test]
fn direction_rule_and_both_tie_breaks() {
    // Above the centre line: up. Below: down.
    assert_eq!(
        push_of(&scene([0.5, 0.3], &[[0.2, 0.32]])).direction,
        Direction::Up
    );
    assert_eq!(
        push_of(&scene([0.5, 0.3], &[[0.2, 0.28]])).direction,
        Direction::Down
    );
    // On the centre line: compare with the shelf centre (y = 0.3); ≤ goes down.
    assert_eq!(
        push_of(&scene([0.5, 0.3], &[[0.2, 0.3]])).direction,
        Direction::Down
    );
    assert_eq!(
        push_of(&scene([0.5, 0.4], &[[0.2, 0.4]])).direction,
        Direction::Up
    );
    assert_eq!(
        push_of(&scene([0.5, 0.2], &[[0.2, 0.2]])).direction,
        Direction::Down
    );
}

#[test]
fn waypoints_follow_the_design_layout() {
    // By hand: lane y = 0.32 − (0.04 + 0.03 + 0.005) = 0.245, reach = min(0.2 + 0.03,
    // 0.5 − 0.075) = 0.23, sweep end = 0.37 + 0.03 + 0.04 = 0.44, outside x = −0.05.
    let p = push_of(&scene([0.5, 0.3], &[[0.2, 0.32]]));
    let want = [
        [-0.05, 0.3],
        [-0.05, 0.245],
        [0.23, 0.245],
        [0.23, 0.44],
        [-0.05, 0.44],
    ];
    assert_eq!(p.waypoints.len(), want.len());
    for (got, want) in p.waypoints.iter().zip(want) {
        assert!(got.distance(DVec2::from(want)) < 1e-12, "{got} vs {want:?}");
    }
    assert_eq!(p.objects, vec![0]);
    // A deep cluster: the reach stops r + arm + 5 mm short of the target.
    let p = push_of(&scene([0.5, 0.3], &[[0.44, 0.32]]));
    assert!((p.waypoints[2].x - (0.5 - 0.075)).abs() < 1e-12);
}

#[test]
fn a_lane_margin_moves_only_the_insertion_lane_away_from_the_group() {
    use phpush::push::{Margins, SweepAt, paper_reach};
    // The scene of the layout test: the paper lane is at y = 0.245, 5 mm
    // below the cylinder's edge band; a 1 cm lane margin puts it at 0.235
    // and leaves every other waypoint where it was, for each primitive.
    let s = scene([0.5, 0.3], &[[0.2, 0.32]]);
    let p = push_of(&s);
    let region = path_region(&s, &s.config());
    let reach = paper_reach(&s, &region, &p.rect);
    let wide = Margins {
        lane: 0.01,
        ..Margins::default()
    };
    let at = |m| SweepAt {
        scene: &s,
        region: &region,
        rect: &p.rect,
        dir: p.direction,
        reach,
        m,
    };
    let (paper, wider) = (at(Margins::default()), at(wide));
    let pairs = [
        (paper.full(), wider.full()),
        (paper.short().unwrap(), wider.short().unwrap()),
    ];
    for (paper, copy) in pairs {
        assert!((paper[1].y - 0.245).abs() < 1e-12, "{paper:?}");
        for (i, (a, b)) in paper.iter().zip(&copy).enumerate() {
            let want = if i == 1 || i == 2 {
                DVec2::new(a.x, a.y - 0.01)
            } else {
                *a
            };
            assert!(b.distance(want) < 1e-12, "waypoint {i}: {b} vs {want}");
        }
    }
}

#[test]
fn sweep_is_clamped_off_the_north_wall() {
    // Wanted end y = 0.45 + 0.07 + 0.07 = 0.59, but the capsule must keep 1 mm off y = 0.6.
    let p = push_of(&scene([0.5, 0.45], &[[0.2, 0.48]]));
    assert_eq!(p.direction, Direction::Up);
    let end = p.waypoints[3].y;
    assert!((end - (0.6 - 0.04 - 0.001)).abs() < 1e-6, "end = {end}");
}

fn walls(s: &Scene) -> Vec<(Pose, Cuboid)> {
    let (d, w, t) = (s.shelf.depth as f32, s.shelf.width as f32, 0.05f32);
    let boxed = |cx: f32, cy: f32, hx: f32, hy: f32| {
        (Pose::translation(cx, cy), Cuboid::new(Vec2::new(hx, hy)))
    };
    vec![
        boxed(d / 2.0 + t, -t, d / 2.0 + t, t),
        boxed(d / 2.0 + t, w + t, d / 2.0 + t, t),
        boxed(d + t, w / 2.0, t, w / 2.0 + 2.0 * t),
    ]
}

/// The arm capsule, moving along one waypoint segment, never touches a wall.
fn assert_segment_clear(s: &Scene, heading: DVec2, from: DVec2, to: DVec2, what: &str) {
    let (a, b) = arm_segment(s, from, heading);
    let f = |v: DVec2| Vec2::new(v.x as f32, v.y as f32);
    // 0.5 mm under the real radius: the planner keeps 1 mm, f32 keeps the rest.
    let capsule = Capsule::new(f(a), f(b), s.arm.radius as f32 - 0.0005);
    let vel = f(to - from);
    for (pose, wall) in walls(s) {
        let start = query::distance(&Pose::IDENTITY, &capsule, &pose, &wall)
            .unwrap()
            .distance;
        assert!(start > 0.0, "{what}: capsule starts in a wall");
        let opts = ShapeCastOptions::with_max_time_of_impact(1.0);
        let hit = query::cast_shapes(
            &Pose::IDENTITY,
            vel,
            &capsule,
            &pose,
            Vec2::ZERO,
            &wall,
            opts,
        )
        .unwrap();
        assert!(
            hit.is_none(),
            "{what}: capsule hits a wall between {from} and {to}"
        );
    }
}

#[test]
fn no_sweep_of_the_suite_enters_a_wall_and_each_covers_the_region() {
    let params = TopologyParams::default();
    let mut checked = 0;
    for f in scene_files(&["scenes".into()]).unwrap() {
        let s = load_scene(&f).unwrap();
        let cfg = s.config();
        let an = Analysis::new(&s, &cfg, &params);
        let heading = an.region.frame.heading();
        for p in an.pushes(&s, &cfg) {
            for (k, seg) in p.waypoints.windows(2).enumerate() {
                let what = format!("{} push r={:?} segment {k}", f.display(), p.radius);
                assert_segment_clear(&s, heading, seg[0], seg[1], &what);
            }
            // Sideways travel in the region's frame: the arm's swept band starts
            // clear of the cluster and its leading edge ends past Π(X)'s far side,
            // unless a wall is in the way, in which case the arm stops at the wall.
            let local: Vec<DVec2> = p
                .waypoints
                .iter()
                .map(|w| an.region.frame.to_local(*w))
                .collect();
            let (lane, end, a, r) = (local[2].y, local[3].y, s.arm.radius, s.object_radius);
            let at_wall = |w: DVec2| arm_clearance(&s, w, heading) < WALL_CLEARANCE + 1e-6;
            let (band, rect, sg) = (an.region.band, p.rect, p.direction.sign());
            let (near, far) = match p.direction {
                Direction::Up => (rect.min.y, band.max.y),
                Direction::Down => (rect.max.y, band.min.y),
            };
            let name = f.display();
            assert!(
                sg * (near - (lane + sg * a)) >= r - 1e-9 || at_wall(p.waypoints[2]),
                "{name}: lane"
            );
            assert!(
                sg * (end + sg * a - far) >= 0.0 || at_wall(p.waypoints[3]),
                "{name}: short of Π"
            );
            assert!(sg * (end - lane) > 0.0, "{name}: sweeps the wrong way");
            checked += 1;
        }
    }
    assert!(checked >= 121, "only {checked} pushes checked");
}
