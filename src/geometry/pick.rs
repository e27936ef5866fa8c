//! The pick primitive's geometry (docs/design.md, "Pick"): a straight lane
//! from the open edge to one obstacle, the tool's room along it, and the
//! arm path that reaches in, closes on the cylinder, draws it out and sets
//! it down at `arm.place`.

use glam::DVec2;

use super::walls::{WALL_CLEARANCE, outside_x, segment_distance, wall_segments};
use crate::scene::{Config, Scene, Tool};
use crate::sim::{Grasp, PRESSED};

/// Room each finger needs beside the cylinder, beyond its own width (m).
pub const FINGER_ROOM: f64 = 0.005;
/// The gap a gripper's palm stops short of the cylinder's face (m): the
/// fingers close around it from there.
const GRIPPER_STANDOFF: f64 = 0.005;
/// The gap a suction cup stops short of the face (m): the cup's lip
/// reaches over it.
const SUCTION_STANDOFF: f64 = 0.001;
/// How far a suction cup's seal reaches across the face from the arm's
/// axis, over the cylinder's radius.
const SUCTION_ACROSS: f64 = 0.5;
/// Widest gap between the tool and the face in which it still closes on
/// the cylinder, over the standoff it plans (m): the fingers are longer
/// than the cylinder is deep; a cup's bellows gives 1 cm.
const GRIPPER_REACH: f64 = 0.02;
const SUCTION_REACH: f64 = 0.01;
/// The lanes tried, as angles off straight in (degrees), nearest first.
const LANE_ANGLES: [f64; 13] = [
    0.0, 5.0, -5.0, 10.0, -10.0, 15.0, -15.0, 20.0, -20.0, 25.0, -25.0, 30.0, -30.0,
];
/// How far past the open edge a carried cylinder's surface is before the
/// arm turns for the place (m).
const CARRY_CLEAR: f64 = 0.01;

/// What a pick keeps in hand for a world it does not know exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PickMargins {
    /// How far the tool's footprint keeps off every wall (m).
    pub wall: f64,
    /// How much further from the arm the cylinder's face may be along the
    /// lane than planned (m): the tool goes in deep enough that a face this
    /// much further is still within its reach ([`Grasp::gap`]), pressing
    /// into a face where it is as planned by at most [`PRESSED`], as a
    /// compliant cup or pad may.
    pub along: f64,
}

impl Default for PickMargins {
    /// The rule's 1 mm off the walls, the cylinder where it is seen.
    fn default() -> Self {
        PickMargins {
            wall: WALL_CLEARANCE,
            along: 0.0,
        }
    }
}

/// One pick as planned.
#[derive(Clone, Debug, PartialEq)]
pub struct Pick {
    /// The obstacle picked.
    pub object: usize,
    /// Unit heading of the lane, into the shelf.
    pub heading: DVec2,
    /// Tip waypoints: into the lane outside the shelf, the grasp, out of
    /// the shelf, the place.
    pub waypoints: Vec<DVec2>,
    /// Where the tool closes.
    pub grasp: Grasp,
}

/// Why an obstacle cannot be picked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoPick {
    /// The gripper's fingers do not fit beside the cylinder on some lane:
    /// the room on its two sides (m) on the straight lane.
    NoRoom {
        /// Room beside the cylinder towards the S wall (m).
        south: f64,
        /// Room towards the N wall (m).
        north: f64,
    },
    /// Every lane is blocked by another cylinder or cuts into a wall.
    NoLane,
    /// The cylinder is wider than the gripper opens.
    TooWide,
}

impl std::fmt::Display for NoPick {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoPick::NoRoom { south, north } => write!(
                f,
                "no room for the gripper's fingers: {:.1} cm beside it on the S side, {:.1} cm on the N",
                south * 100.0,
                north * 100.0
            ),
            NoPick::NoLane => f.write_str(
                "no lane: every lane in is blocked by another cylinder or cuts into a wall",
            ),
            NoPick::TooWide => f.write_str("the cylinder is wider than the gripper opens"),
        }
    }
}

/// How the tool goes in for a pick: its footprint and its reach.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tooling {
    /// Half the footprint's width across the lane (m).
    half: f64,
    /// How far past the cylinder's centre the footprint reaches along the
    /// lane (m; < 0 short of it).
    reach: f64,
    /// The gap the palm stops at, short of the face (m).
    standoff: f64,
    /// How far off the axis the tool takes the cylinder ([`Grasp::lateral`]).
    lateral: f64,
    /// The widest gap it takes it across ([`Grasp::gap`]).
    gap: f64,
}

/// The ways the scene's tool can go in, the most forgiving first: a gripper
/// opened as wide as it opens, half as far past the cylinder, and a finger
/// width plus [`FINGER_ROOM`] (its play across the lane being what the
/// open fingers leave beside the cylinder); suction one way.
fn toolings(scene: &Scene) -> Vec<Tooling> {
    let (arm, r) = (scene.arm.radius, scene.object_radius);
    match scene.arm.tool {
        Tool::Gripper => {
            let widest = scene.arm.gripper_aperture / 2.0 - r;
            let mut plays = vec![widest, (widest + FINGER_ROOM) / 2.0, FINGER_ROOM];
            plays.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            plays
                .into_iter()
                .map(|play| Tooling {
                    // The fingers slide in beside the cylinder to its widest part.
                    half: arm.max(r + play + scene.arm.gripper_width),
                    reach: 0.0,
                    standoff: GRIPPER_STANDOFF,
                    lateral: play,
                    gap: GRIPPER_STANDOFF + GRIPPER_REACH,
                })
                .collect()
        }
        Tool::Suction => vec![Tooling {
            half: arm,
            reach: -r,
            standoff: SUCTION_STANDOFF,
            lateral: SUCTION_ACROSS * r,
            gap: SUCTION_STANDOFF + SUCTION_REACH,
        }],
    }
}

/// The pick of obstacle `object` in `config` on the nearest lane to
/// straight in that the tool fits, or why there is none.
pub fn plan_pick(scene: &Scene, config: &Config, object: usize) -> Result<Pick, NoPick> {
    plan_pick_with(scene, config, object, PickMargins::default())
}

/// [`plan_pick`] with margins `m`: a planner told of noise keeps its lanes
/// as far off the walls as its sweeps, and reaches in for a face that may
/// be further than it saw it.
pub fn plan_pick_with(
    scene: &Scene,
    config: &Config,
    object: usize,
    m: PickMargins,
) -> Result<Pick, NoPick> {
    let wall = m.wall;
    let r = scene.object_radius;
    if scene.arm.tool == Tool::Gripper && scene.arm.gripper_aperture < 2.0 * (r + FINGER_ROOM) {
        return Err(NoPick::TooWide);
    }
    let c = config.obstacles[object];
    let ways = toolings(scene);
    LANE_ANGLES
        .iter()
        .flat_map(|deg| {
            ways.iter()
                .map(move |t| (DVec2::from_angle(deg.to_radians()), t))
        })
        .find_map(|(heading, t)| {
            lane_is_free(scene, config, object, heading, wall, t)
                .then(|| pick_on(scene, c, object, heading, t, m.along))
        })
        .ok_or_else(|| match scene.arm.tool {
            Tool::Gripper => {
                let (south, north) = side_room(scene, config, object);
                if south.min(north) < scene.arm.gripper_width + FINGER_ROOM {
                    NoPick::NoRoom { south, north }
                } else {
                    NoPick::NoLane
                }
            }
            Tool::Suction => NoPick::NoLane,
        })
}

/// The obstacles in the way of the straight lane to obstacle `object`
/// (the most forgiving way the tool goes in), nearest the opening first:
/// picked off first, they may open that lane.
pub fn in_the_lane(scene: &Scene, config: &Config, object: usize) -> Vec<usize> {
    let (Some(tool), Some(c)) = (
        toolings(scene).first().copied(),
        config.obstacles.get(object),
    ) else {
        return Vec::new();
    };
    let front = *c + DVec2::X * tool.reach;
    let mut ways: Vec<(usize, f64)> = config
        .present()
        .filter(|&(i, p)| i != object && !strip_clear(scene, front, DVec2::X, tool.half, p))
        .map(|(i, p)| (i, p.x))
        .collect();
    ways.sort_by(|a, b| a.1.total_cmp(&b.1));
    ways.into_iter().map(|(i, _)| i).collect()
}

/// A cylinder centred at `p` clears the strip `half` either side of the
/// line along `heading` that ends at `front`: across beyond its
/// half-width, or along beyond its front.
fn strip_clear(scene: &Scene, front: DVec2, heading: DVec2, half: f64, p: DVec2) -> bool {
    let d = p - front;
    let along = d.dot(heading).max(0.0);
    let across = (d.perp_dot(heading).abs() - half).max(0.0);
    along.hypot(across) >= scene.object_radius
}

/// The tool's footprint along the lane, a strip of its width from outside
/// the shelf to as far as it reaches ([`Tooling`]), clear of every other
/// cylinder and `wall` off the walls.
fn lane_is_free(
    scene: &Scene,
    config: &Config,
    object: usize,
    heading: DVec2,
    wall: f64,
    tool: &Tooling,
) -> bool {
    let (half, reach) = (tool.half, tool.reach);
    let c = config.obstacles[object];
    let front = c + heading * reach;
    let back = on_x(front, heading, outside_x(scene) - half);
    let side = heading.perp() * half;
    let edges = [
        (back + side, front + side),
        (back - side, front - side),
        (front + side, front - side),
    ];
    let inside = |p: DVec2| {
        p.x <= scene.shelf.depth - wall && (wall..=scene.shelf.width - wall).contains(&p.y)
    };
    let walls_clear = inside(front + side)
        && inside(front - side)
        && edges.iter().all(|&(a, b)| {
            wall_segments(scene)
                .iter()
                .all(|&(p, q)| segment_distance(a, b, p, q) >= wall)
        });
    let apart = |p: DVec2| strip_clear(scene, front, heading, half, p);
    let others_clear = std::iter::once(config.target)
        .chain(
            config
                .present()
                .filter(|&(i, _)| i != object)
                .map(|(_, p)| p),
        )
        .all(apart);
    walls_clear && others_clear
}

/// The room beside obstacle `object` across the straight lane (m): from
/// its surface to the nearest wall or cylinder surface level with it, on
/// its S and N sides.
pub fn side_room(scene: &Scene, config: &Config, object: usize) -> (f64, f64) {
    let r = scene.object_radius;
    let c = config.obstacles[object];
    let mut south = c.y - r;
    let mut north = scene.shelf.width - c.y - r;
    let others = std::iter::once(config.target).chain(
        config
            .present()
            .filter(|&(i, _)| i != object)
            .map(|(_, p)| p),
    );
    for p in others {
        let along = (p.x - c.x).abs();
        if along >= 2.0 * r {
            continue;
        }
        // The gap between the surfaces across the lane, at the depth where
        // they come closest.
        let across = (p.y - c.y).abs() - (4.0 * r * r - along * along).sqrt();
        let gap = across.max(0.0);
        if p.y < c.y {
            south = south.min(gap);
        } else {
            north = north.min(gap);
        }
    }
    (south.max(0.0), north.max(0.0))
}

/// The point on the line through `p` along `heading` whose x is `x`.
fn on_x(p: DVec2, heading: DVec2, x: f64) -> DVec2 {
    p - heading * ((p.x - x) / heading.x)
}

/// The arm path of a pick of the cylinder at `c` along `heading`, its
/// grasp deep enough for a face up to `along` further ([`PickMargins`]).
fn pick_on(
    scene: &Scene,
    c: DVec2,
    object: usize,
    heading: DVec2,
    tool: &Tooling,
    along: f64,
) -> Pick {
    let (arm, r) = (scene.arm.radius, scene.object_radius);
    let standoff = tool.standoff.min(tool.gap - along).max(-PRESSED);
    let grasp_tip = c - heading * (arm + r + standoff);
    let entry = on_x(grasp_tip, heading, outside_x(scene));
    let offset = c - grasp_tip;
    // Out until the carried cylinder's surface is past the open edge.
    let exit = on_x(grasp_tip, heading, -(r + CARRY_CLEAR) - offset.x);
    let place = DVec2::from(scene.arm.place_point()) - offset;
    Pick {
        object,
        heading,
        waypoints: vec![entry, grasp_tip, exit, place],
        grasp: Grasp {
            object,
            at: 1,
            lateral: tool.lateral,
            gap: tool.gap,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::toy_scene;

    #[test]
    fn a_free_cylinder_is_picked_straight_in_and_set_down_at_the_place() {
        let s = toy_scene([0.5, 0.3], &[[0.3, 0.3]]);
        let p = plan_pick(&s, &s.config(), 0).expect("a free cylinder");
        assert_eq!(p.heading, DVec2::X);
        let g = p.waypoints[1];
        assert!((g.x - (0.3 - 0.075)).abs() < 1e-12, "{g}");
        let held = s.config().obstacles[0] - g;
        assert!(p.grasp.captures(&s, g, p.heading, g + held));
        let set_down = *p.waypoints.last().unwrap() + held;
        assert!(set_down.distance(DVec2::from(s.arm.place_point())) < 1e-12);
        assert!(p.waypoints[2].x + held.x + s.object_radius < 0.0);
    }

    #[test]
    fn a_gripper_opens_as_wide_as_the_room_beside_the_cylinder_lets_it() {
        let free = toy_scene([0.5, 0.3], &[[0.3, 0.3]]);
        let p = plan_pick(&free, &free.config(), 0).unwrap();
        assert!(
            (p.grasp.lateral - 0.02).abs() < 1e-12,
            "{}",
            p.grasp.lateral
        );
        // 3 cm between the surfaces: room for a finger and 5 mm, no wider.
        let tight = toy_scene([0.5, 0.3], &[[0.3, 0.3], [0.3, 0.39]]);
        let p = plan_pick(&tight, &tight.config(), 0).unwrap();
        assert!(
            (p.grasp.lateral - FINGER_ROOM).abs() < 1e-12,
            "{}",
            p.grasp.lateral
        );
    }

    #[test]
    fn a_gripper_needs_a_finger_and_5_mm_beside_the_cylinder() {
        // 1 cm to the S wall: less than 1.8 cm + 5 mm, on any lane.
        let s = toy_scene([0.5, 0.3], &[[0.3, 0.04]]);
        let why = plan_pick(&s, &s.config(), 0).unwrap_err();
        match why {
            NoPick::NoRoom { south, north } => {
                assert!((south - 0.01).abs() < 1e-9, "{south}");
                assert!(north > 0.4, "{north}");
            }
            other => panic!("{other:?}"),
        }
        // Suction takes it by its face.
        let mut s = s;
        s.arm.tool = Tool::Suction;
        assert!(plan_pick(&s, &s.config(), 0).is_ok());
    }

    #[test]
    fn a_cylinder_behind_another_has_no_lane_until_that_one_is_gone() {
        let s = toy_scene([0.55, 0.3], &[[0.35, 0.3], [0.2, 0.3]]);
        let mut c = s.config();
        let blocked = plan_pick(&s, &c, 0);
        // A tilted lane may pass beside the front one; it must not cross it.
        if let Ok(p) = &blocked {
            let front = c.obstacles[1];
            let d = crate::walls::point_segment_distance(front, p.waypoints[0], p.waypoints[1]);
            let narrowest = toolings(&s)
                .iter()
                .map(|t| t.half)
                .fold(f64::INFINITY, f64::min);
            assert!(d >= narrowest + s.object_radius - 1e-9, "{d}");
            assert_ne!(p.heading, DVec2::X);
        }
        c.remove(1, DVec2::from(s.arm.place_point()));
        let p = plan_pick(&s, &c, 0).expect("the lane is free");
        assert_eq!(p.heading, DVec2::X);
    }
}
