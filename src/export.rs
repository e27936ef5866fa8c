//! A plan as a robot runs it: the whole episode as a timed tool-tip
//! trajectory in the robot's base frame.
//!
//! The episode is the path the executor drives (and `execution_time_s`
//! times): from home outside the shelf to each push's first waypoint and
//! along its waypoints, then to the start of the final reach and in to the
//! grasp point, all at `arm.speed` and at `arm.push_height` above the shelf
//! floor. The tool's yaw is the arm's heading; it turns only outside the
//! shelf, at the start of the move to the next push. A pick pauses
//! `arm.grasp_time` at its grasp while the tool closes, and as long at its
//! place while it opens; the samples that begin those pauses name the
//! tool's event.

use glam::DVec2;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::reach::reach_path;
use crate::region::path_region;
use crate::scene::{Config, Scene, Tool};

/// Where the shelf frame lies in the robot's base frame: the shelf frame's
/// origin (the open edge at the S wall, on the shelf floor) and the angle
/// of its x axis (depth, into the shelf) from the base's x axis, about the
/// base's vertical z axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ShelfPose {
    /// Origin x in the base frame (m).
    pub x: f64,
    /// Origin y in the base frame (m).
    pub y: f64,
    /// Height of the shelf floor in the base frame (m).
    pub z: f64,
    /// Yaw of the shelf's x axis (rad).
    pub yaw: f64,
}

impl ShelfPose {
    /// A shelf point in the base frame's horizontal plane.
    pub fn to_base(&self, p: DVec2) -> DVec2 {
        DVec2::new(self.x, self.y) + DVec2::from_angle(self.yaw).rotate(p)
    }

    /// A base-frame point back in the shelf frame.
    pub fn to_shelf(&self, q: DVec2) -> DVec2 {
        DVec2::from_angle(-self.yaw).rotate(q - DVec2::new(self.x, self.y))
    }
}

/// One stretch of the episode at one arm heading: from where the arm is to
/// a push's last waypoint, or to the grasp point.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    /// The arm's heading (shelf frame, unit).
    pub heading: DVec2,
    /// Tip points, the first being where the arm starts the leg.
    pub points: Vec<DVec2>,
    /// Where the arm stands still while its tool works: a pick's grasp and
    /// place.
    pub pauses: Vec<Pause>,
}

/// The arm standing still at one point of a leg while its tool works.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pause {
    /// The point of the leg ([`Leg::points`]) it stands at.
    pub at: usize,
    /// How long (s): `arm.grasp_time`.
    pub seconds: f64,
    /// What the tool does meanwhile.
    pub event: ToolEvent,
}

/// What a pick's tool does during a [`Pause`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolEvent {
    /// The gripper closes on the cylinder.
    Close,
    /// The gripper opens and lets it go.
    Open,
    /// The suction cup takes hold.
    SuctionOn,
    /// The suction cup lets go.
    SuctionOff,
}

impl ToolEvent {
    /// The event's name, as the samples give it.
    pub fn as_str(self) -> &'static str {
        match self {
            ToolEvent::Close => "close",
            ToolEvent::Open => "open",
            ToolEvent::SuctionOn => "suction_on",
            ToolEvent::SuctionOff => "suction_off",
        }
    }

    /// The events that take and let go of a cylinder with `tool`.
    fn of(tool: Tool) -> (ToolEvent, ToolEvent) {
        match tool {
            Tool::Gripper => (ToolEvent::Close, ToolEvent::Open),
            Tool::Suction => (ToolEvent::SuctionOn, ToolEvent::SuctionOff),
        }
    }
}

/// One push of a plan: its tip waypoints and, if known, the arm's heading.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPush {
    /// Tip waypoints (shelf frame).
    pub waypoints: Vec<DVec2>,
    /// Heading of the arm (`None`: taken from Π(X) of the state before it).
    pub heading: Option<DVec2>,
    /// A pick's grasp (`None` for a push).
    pub grasp: Option<crate::sim::Grasp>,
}

/// The legs of an episode: `pushes` from the scene's start, each push's
/// state after it in `states` (the configuration its heading is taken
/// from), then the final reach from the last state. Where `states` is
/// shorter than `pushes`, the last state it has stands for the rest.
pub fn episode_legs(scene: &Scene, pushes: &[PlannedPush], states: &[Config]) -> Vec<Leg> {
    let start = scene.config();
    let mut at = reach_path(scene, &start)[0];
    let mut legs = Vec::with_capacity(pushes.len() + 1);
    for (i, p) in pushes.iter().enumerate() {
        let before = states[..i.min(states.len())].last().unwrap_or(&start);
        let heading = p
            .heading
            .unwrap_or_else(|| path_region(scene, before).frame.heading());
        let points: Vec<DVec2> = std::iter::once(at)
            .chain(p.waypoints.iter().copied())
            .collect();
        at = *points.last().unwrap_or(&at);
        let pauses = p.grasp.map_or_else(Vec::new, |g| {
            let (take, release) = ToolEvent::of(scene.arm.tool);
            let seconds = scene.arm.grasp_time;
            vec![
                Pause {
                    at: g.at + 1,
                    seconds,
                    event: take,
                },
                Pause {
                    at: points.len() - 1,
                    seconds,
                    event: release,
                },
            ]
        });
        legs.push(Leg {
            heading,
            points,
            pauses,
        });
    }
    let end = states.last().unwrap_or(&start);
    let reach = reach_path(scene, end);
    legs.push(Leg {
        heading: path_region(scene, end).frame.heading(),
        points: std::iter::once(at).chain(reach).collect(),
        pauses: Vec::new(),
    });
    legs
}

/// One timed pose of the tool tip in the base frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Sample {
    /// Time from the start of the episode (s).
    pub t: f64,
    /// Tip position in the base frame (m).
    pub x: f64,
    /// Tip position in the base frame (m).
    pub y: f64,
    /// Tip height in the base frame (m).
    pub z: f64,
    /// Tool yaw about the base's z axis (rad): the arm's heading.
    pub yaw: f64,
    /// True where the sample is a waypoint of the plan (or of the reach).
    pub waypoint: bool,
    /// What the tool does from this sample to the next, where the arm
    /// stands still for it (a pick's grasp and place); absent elsewhere.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tool: Option<ToolEvent>,
}

/// A timed trajectory.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trajectory {
    /// The shelf's pose it was expressed with.
    pub shelf_pose: ShelfPose,
    /// Tip speed along the path (m/s): the scene's `arm.speed`.
    pub speed: f64,
    /// Samples per second between waypoints.
    pub rate_hz: f64,
    /// Time of the last sample (s).
    pub duration_s: f64,
    /// The samples, in time order, each waypoint among them exactly.
    pub samples: Vec<Sample>,
}

/// Most samples per second: past this a trajectory of a long episode runs
/// to gigabytes and no arm controller reads it faster.
pub const MAX_RATE_HZ: f64 = 10_000.0;
/// Longest episode exported (s): a day of arm time.
pub const MAX_DURATION_S: f64 = 86_400.0;
/// Most samples in one trajectory: gigabytes of CSV, more than any
/// controller reads.
pub const MAX_SAMPLES: u64 = 50_000_000;
/// How far in front of the shelf (m) a waypoint of the approach lane may lie.
pub const LANE_DEPTH: f64 = 1.0;
/// Largest shelf yaw (rad) accepted: past it a turn is lost to rounding.
pub const MAX_POSE_YAW: f64 = 1_000.0;
/// Farthest the shelf frame may be from the base frame's origin (m).
pub const MAX_POSE_OFFSET: f64 = 1_000.0;

/// A sample rate is in (0, [`MAX_RATE_HZ`]] Hz.
pub fn check_rate(rate_hz: f64) -> Result<()> {
    if rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "the rate must be in (0, {MAX_RATE_HZ}] Hz, got {}",
            crate::error::readable(rate_hz)
        )))
    }
}

/// The shelf pose is finite and within [`MAX_POSE_OFFSET`] of the base.
pub fn check_pose(pose: &ShelfPose) -> Result<()> {
    let near = [pose.x, pose.y, pose.z]
        .iter()
        .all(|v| v.is_finite() && v.abs() <= MAX_POSE_OFFSET);
    if near && pose.yaw.is_finite() && pose.yaw.abs() <= MAX_POSE_YAW {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "the shelf pose must be finite, its origin within {MAX_POSE_OFFSET} m of the base's and its yaw within ±{MAX_POSE_YAW} rad"
        )))
    }
}

/// Every leg can be driven: its tip points inside the shelf or in the
/// approach lane in front of it ([`LANE_DEPTH`]), its heading a unit
/// vector; `what(i)` names leg `i` in the message.
pub fn check_legs(scene: &Scene, legs: &[Leg], what: impl Fn(usize) -> String) -> Result<()> {
    let (d, w) = (scene.shelf.depth, scene.shelf.width);
    let tol = 1e-9;
    for (i, leg) in legs.iter().enumerate() {
        // Written so that a NaN heading fails too.
        let unit = (leg.heading.length() - 1.0).abs() <= 1e-6;
        if !unit {
            return Err(Error::Input(format!(
                "{}: the heading ({}, {}) is not a unit vector",
                what(i),
                crate::error::readable(leg.heading.x),
                crate::error::readable(leg.heading.y)
            )));
        }
        // In front of the open edge there are no walls: the lane reaches
        // beside the shelf there too, where picks set their cylinders down.
        let outside = leg.points.iter().find(|p| {
            let before = p.x >= -LANE_DEPTH - tol
                && p.x < 0.0
                && p.y >= -LANE_DEPTH - tol
                && p.y <= w + LANE_DEPTH + tol;
            let inside = p.x >= -tol && p.x <= d + tol && p.y >= -tol && p.y <= w + tol;
            !(before || inside)
        });
        if let Some(p) = outside {
            return Err(Error::Input(format!(
                "{}: the waypoint ({}, {}) is outside the shelf ({d} × {w} m) and the lane \
                 {LANE_DEPTH} m in front of and beside its open edge: the arm would pass through a wall",
                what(i),
                crate::error::readable(p.x),
                crate::error::readable(p.y)
            )));
        }
    }
    Ok(())
}

/// The episode's duration (s) and sample count at `rate_hz`, refused past
/// [`MAX_DURATION_S`] or [`MAX_SAMPLES`] before any sample is made.
pub fn episode_size(scene: &Scene, legs: &[Leg], rate_hz: f64) -> Result<(f64, u64)> {
    let mut duration = 0.0;
    let mut samples = 1u64;
    for leg in legs {
        duration += leg.pauses.iter().map(|p| p.seconds).sum::<f64>();
        samples = samples.saturating_add(leg.pauses.len() as u64);
        for seg in leg
            .points
            .windows(2)
            .filter(|s| s[0].distance(s[1]) >= 1e-12)
        {
            let t = seg[0].distance(seg[1]) / scene.arm.speed;
            duration += t;
            samples = samples.saturating_add((t * rate_hz).ceil() as u64 + 1);
        }
    }
    if duration > MAX_DURATION_S || samples > MAX_SAMPLES {
        return Err(Error::Input(format!(
            "the episode takes {} s of arm time and {} samples at {rate_hz} Hz; \
             export takes at most {MAX_DURATION_S} s and {MAX_SAMPLES} samples",
            crate::error::readable(duration),
            samples
        )));
    }
    Ok((duration, samples))
}

/// The samples of `legs` at `rate_hz`, made as they are read (constant
/// memory), at the scene's arm speed and push height in the base frame of
/// `pose`. Every waypoint is a sample; between two waypoints the samples
/// are 1/`rate_hz` apart. The yaw is wrapped to (−π, π].
pub fn samples<'a>(
    scene: &Scene,
    legs: &'a [Leg],
    pose: ShelfPose,
    rate_hz: f64,
) -> impl Iterator<Item = Sample> + 'a {
    let speed = scene.arm.speed;
    let z = pose.z + scene.arm.push_height_for(scene.object_height);
    let dt = 1.0 / rate_hz;
    let put = move |t: f64, p: DVec2, heading: DVec2, waypoint: bool| {
        let q = pose.to_base(p);
        Sample {
            t,
            x: q.x,
            y: q.y,
            z,
            yaw: wrap(pose.yaw + heading.y.atan2(heading.x)),
            waypoint,
            tool: None,
        }
    };
    let home = legs
        .first()
        .and_then(|l| l.points.first().map(|&p| put(0.0, p, l.heading, true)));
    let mut t = 0.0;
    // Each move to a point, with the pause the arm makes there, if any.
    let moves = legs.iter().flat_map(|leg| {
        leg.points.windows(2).enumerate().map(move |(j, seg)| {
            let pause = leg.pauses.iter().find(|p| p.at == j + 1).copied();
            (seg[0], seg[1], leg.heading, pause)
        })
    });
    home.into_iter().chain(
        moves
            .filter(|(a, b, _, pause)| a.distance(*b) >= 1e-12 || pause.is_some())
            .flat_map(move |(a, b, heading, pause)| {
                let duration = a.distance(b) / speed;
                // Samples strictly inside the segment, then its end exactly; a
                // sample within a millionth of a period of the end is the end.
                let inside = ((duration / dt - 1e-6).ceil() as usize).saturating_sub(1);
                let t0 = t;
                t += duration;
                let end = t;
                t += pause.map_or(0.0, |p| p.seconds);
                let arrive = (duration > 0.0 || pause.is_some()).then(|| Sample {
                    tool: pause.map(|p| p.event),
                    ..put(end, b, heading, true)
                });
                let leave = pause.map(|p| put(end + p.seconds, b, heading, true));
                (1..=inside)
                    .map(move |k| {
                        let s = k as f64 * dt / duration;
                        put(t0 + k as f64 * dt, a.lerp(b, s), heading, false)
                    })
                    .chain(arrive)
                    .chain(leave)
            }),
    )
}

/// An angle in (−π, π].
fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// The whole trajectory in memory ([`samples`] collected), after the
/// checks of [`check_rate`], [`check_pose`] and [`episode_size`].
pub fn trajectory(
    scene: &Scene,
    legs: &[Leg],
    pose: ShelfPose,
    rate_hz: f64,
) -> Result<Trajectory> {
    check_rate(rate_hz)?;
    check_pose(&pose)?;
    let (duration_s, _) = episode_size(scene, legs, rate_hz)?;
    let samples: Vec<Sample> = samples(scene, legs, pose, rate_hz).collect();
    Ok(Trajectory {
        shelf_pose: pose,
        speed: scene.arm.speed,
        rate_hz,
        duration_s: samples.last().map_or(duration_s, |s| s.t),
        samples,
    })
}
