//! Algorithm 3: the direction and the arm sweep of one paper push.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::frame::{Frame, Rect};
use crate::region::PathRegion;
use crate::scene::{Config, Scene};
use crate::topology::{Components, crccc};
use crate::walls::{WALL_CLEARANCE, arm_clearance, outside_x};

/// Gap between the arm and the rectangle's discs when entering the side lane (m).
pub const LANE_MARGIN: f64 = 0.005;
/// How far the arm's rounded end stops short of the target's surface (m).
pub const TARGET_STANDOFF: f64 = 0.005;
/// How far past Π(X)'s edge a short sweep leaves the centres it pushes (m).
pub const SHORT_MARGIN: f64 = 0.01;
/// Room left beyond the packed rows of a sweep that leaves room (m).
pub const ROOM_MARGIN: f64 = 0.005;
/// Centroids closer than this count as equal in the direction rule.
const TIE_TOL: f64 = 1e-9;

/// Which way a sweep pushes, in the region's frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Towards +y (the N side): SweepingBottomToTop.
    Up,
    /// Towards −y (the S side): SweepingTopToBottom.
    Down,
}

impl Direction {
    /// +1 for up, −1 for down.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Up => 1.0,
            Direction::Down => -1.0,
        }
    }
}

/// One push of Algorithm 3 on the cluster CC(X, r)_c.
#[derive(Clone, Debug, PartialEq)]
pub struct Push {
    /// The radius r; `None` when R_{ν,h} was empty and the whole region is one group.
    pub radius: Option<f64>,
    /// Scene indices of the cluster's obstacles.
    pub objects: Vec<usize>,
    /// R(X, r) in the region's frame.
    pub rect: Rect,
    /// The direction rule's choice.
    pub direction: Direction,
    /// Arm tip waypoints in shelf coordinates: home, side lane outside, insert,
    /// sweep, retract.
    pub waypoints: Vec<DVec2>,
}

/// The direction rule of Algorithm 3, with both tie-breaks.
pub fn direction(rect: &Rect, region: &PathRegion, scene: &Scene) -> Direction {
    let c = rect.centre().y;
    let cp = region.centre_y();
    if c > cp + TIE_TOL {
        Direction::Up
    } else if c < cp - TIE_TOL {
        Direction::Down
    } else {
        let shelf_centre = DVec2::new(scene.shelf.depth, scene.shelf.width) * 0.5;
        let cw = region.frame.to_local(shelf_centre).y;
        if c <= cw + TIE_TOL {
            Direction::Down
        } else {
            Direction::Up
        }
    }
}

/// The paper's push for radius `radius` (`None`: the whole region), or `None`
/// when the region is empty.
pub fn paper_push(
    scene: &Scene,
    config: &Config,
    region: &PathRegion,
    radius: Option<f64>,
) -> Option<Push> {
    cluster_push(scene, config, region, &region.obstacles, radius)
}

/// Algorithm 3 on the clusters of `blockers` (scene indices) at `radius`.
pub fn cluster_push(
    scene: &Scene,
    config: &Config,
    region: &PathRegion,
    blockers: &[usize],
    radius: Option<f64>,
) -> Option<Push> {
    let points: Vec<DVec2> = blockers.iter().map(|&i| config.obstacles[i]).collect();
    let comps = Components::at_radius(&points, radius.unwrap_or(f64::INFINITY));
    let members = comps.closest(&points, region.gripper)?;
    let rect = crccc(&points, members, &region.frame)?;
    let dir = direction(&rect, region, scene);
    Some(Push {
        radius,
        objects: members.iter().map(|&k| blockers[k]).collect(),
        rect,
        direction: dir,
        waypoints: sweep(scene, region, &rect, dir),
    })
}

/// The sweep of docs/design.md: sideways to the lane outside the shelf, insert, sweep
/// across until the trailing edge clears Π(X) by r, retract.
pub fn sweep(scene: &Scene, region: &PathRegion, rect: &Rect, dir: Direction) -> Vec<DVec2> {
    SweepAt {
        scene,
        region,
        rect,
        dir,
        reach: paper_reach(scene, region, rect),
        m: Margins::default(),
    }
    .full()
}

/// The paper's insertion depth (local x): past the rectangle by r, but the
/// arm's rounded end [`TARGET_STANDOFF`] short of the target.
pub fn paper_reach(scene: &Scene, region: &PathRegion, rect: &Rect) -> f64 {
    let (a, r) = (scene.arm.radius, scene.object_radius);
    (rect.max.x + r).min(region.target_local.x - (r + a + TARGET_STANDOFF))
}

/// How far a sweep keeps the arm off the walls, and how much further than
/// its rule it pushes past Π(X)'s far edge. The paper's sweeps use the
/// default: [`WALL_CLEARANCE`] and no overshoot; the robust planners add
/// margins for the noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    /// Least clearance between the arm capsule and any wall (m).
    pub wall: f64,
    /// Extra distance the sweep's end goes past its rule's end (m).
    pub overshoot: f64,
    /// Extra gap between the arm and the group beside which it is
    /// inserted, beyond [`LANE_MARGIN`] (m).
    pub lane: f64,
}

impl Default for Margins {
    fn default() -> Self {
        Margins {
            wall: WALL_CLEARANCE,
            overshoot: 0.0,
            lane: 0.0,
        }
    }
}

/// A sweep of a group's rectangle towards `dir` with the tip inserted to
/// local depth `reach`, kept off the walls and the group by `m`: the full
/// sweep and the variants that stop it sooner.
#[derive(Clone, Copy)]
pub struct SweepAt<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Π(X) of the configuration pushed.
    pub region: &'a PathRegion,
    /// The group's rectangle in Π(X)'s frame.
    pub rect: &'a Rect,
    /// Which way the group is swept.
    pub dir: Direction,
    /// The tip's insertion depth (local x).
    pub reach: f64,
    /// The margins.
    pub m: Margins,
}

impl SweepAt<'_> {
    /// The sweep across until the trailing edge clears Π(X) by r.
    pub fn full(&self) -> Vec<DVec2> {
        let past = self.scene.arm.radius + self.scene.object_radius + self.m.overshoot;
        self.ending(past, self.m.wall)
    }

    /// The sweep stopped as soon as the cylinders it pushes ahead of the
    /// arm are [`SHORT_MARGIN`] past Π(X)'s far edge: the arm's axis ends
    /// a + r − margin inside the band instead of r + a beyond it, so the
    /// group moves no further than it must, and is not driven into the
    /// cylinders beyond the band. `None` when that end is not past the lane.
    pub fn short(&self) -> Option<Vec<DVec2>> {
        let (scene, m) = (self.scene, self.m);
        let past = SHORT_MARGIN + m.overshoot - (scene.arm.radius + scene.object_radius);
        let w = self.ending(past, m.wall);
        let f = &self.region.frame;
        let (lane, end) = (f.to_local(w[2]).y, f.to_local(w[3]).y);
        (self.dir.sign() * (end - lane) > LANE_MARGIN).then_some(w)
    }

    /// The sweep stopped short of the wall it heads for, so that `rows`
    /// rows of cylinders packed against that wall still clear the arm (by
    /// [`ROOM_MARGIN`]): the paper's sweep ends 1 mm off the wall, which
    /// crushes whatever it carries there. `None` when the sweep does not
    /// come that close to the wall, or when stopping short would leave the
    /// arm short of the centre line, where the carried group would stay in
    /// Π(X).
    pub fn leaving_room(&self, rows: usize) -> Option<Vec<DVec2>> {
        let (scene, m) = (self.scene, self.m);
        let room = m.wall + 2.0 * scene.object_radius * rows as f64 + ROOM_MARGIN;
        let full = self.full();
        let past = scene.arm.radius + scene.object_radius + m.overshoot;
        let short = self.ending(past, room);
        let f = &self.region.frame;
        let (end, end_full) = (f.to_local(short[3]).y, f.to_local(full[3]).y);
        let past_centre = self.dir.sign() * (end - self.region.centre_y()) > LANE_MARGIN;
        (past_centre && (end - end_full).abs() > 1e-3).then_some(short)
    }

    /// The sweep whose arm axis ends `past` beyond Π(X)'s far edge
    /// (negative: inside it), its insertion lane kept the margins' wall
    /// clearance off every wall and its gap off the group, and its end
    /// `end_wall` off every wall.
    fn ending(&self, past: f64, end_wall: f64) -> Vec<DVec2> {
        let (scene, region, rect, dir, reach) =
            (self.scene, self.region, self.rect, self.dir, self.reach);
        let sides = (self.m, end_wall);
        let (a, r) = (scene.arm.radius, scene.object_radius);
        let s = dir.sign();
        let (near, far) = match dir {
            Direction::Up => (rect.min.y, region.band.max.y),
            Direction::Down => (rect.max.y, region.band.min.y),
        };
        let centre = region.centre_y();
        let lane = clamp_lateral_to(
            scene,
            &region.frame,
            reach,
            centre,
            near - s * (a + r + LANE_MARGIN + sides.0.lane),
            sides.0.wall,
        );
        let end = clamp_lateral_to(scene, &region.frame, reach, centre, far + s * past, sides.1);
        let f = &region.frame;
        vec![
            outside_on_line(scene, f, centre),
            outside_on_line(scene, f, lane),
            f.to_world(DVec2::new(reach, lane)),
            f.to_world(DVec2::new(reach, end)),
            outside_on_line(scene, f, end),
        ]
    }
}

/// The point of the local line y = `v` whose shelf x is [`outside_x`].
pub fn outside_on_line(scene: &Scene, frame: &Frame, v: f64) -> DVec2 {
    let (sin, cos) = frame.angle.sin_cos();
    let u = (outside_x(scene) - frame.origin.x + sin * v) / cos;
    frame.to_world(DVec2::new(u, v))
}

/// Moves `want` back towards `safe` until the capsule with its tip at local
/// (`u`, y) keeps [`WALL_CLEARANCE`] off every wall.
///
/// Clearance along a translation is concave (distance to a convex wall is
/// convex), so the clear positions form an interval and bisection finds its end.
pub fn clamp_lateral(scene: &Scene, frame: &Frame, u: f64, safe: f64, want: f64) -> f64 {
    clamp_lateral_to(scene, frame, u, safe, want, WALL_CLEARANCE)
}

/// [`clamp_lateral`] keeping `clearance` off every wall.
fn clamp_lateral_to(
    scene: &Scene,
    frame: &Frame,
    u: f64,
    safe: f64,
    want: f64,
    clearance: f64,
) -> f64 {
    let clear = |v: f64| {
        arm_clearance(scene, frame.to_world(DVec2::new(u, v)), frame.heading()) >= clearance
    };
    if clear(want) {
        return want;
    }
    let (mut good, mut bad) = (safe, want);
    for _ in 0..60 {
        let mid = 0.5 * (good + bad);
        if clear(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    good
}
