//! A plan as a robot runs it: the whole episode as a timed tool-tip
//! trajectory in the robot's base frame.
//!
//! The episode is the path the executor drives (and `execution_time_s`
//! times): from home outside the shelf to each push's first waypoint and
//! along its waypoints, then to the start of the final reach and in to the
//! grasp point, all at `arm.speed` and at `arm.push_height` above the shelf
//! floor. The tool's yaw is the arm's heading; it turns only outside the
//! shelf, at the start of the move to the next push.

use glam::DVec2;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::reach::reach_path;
use crate::region::path_region;
use crate::scene::{Config, Scene};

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
}

/// One push of a plan: its tip waypoints and, if known, the arm's heading.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPush {
    /// Tip waypoints (shelf frame).
    pub waypoints: Vec<DVec2>,
    /// Heading of the arm (`None`: taken from Π(X) of the state before it).
    pub heading: Option<DVec2>,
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
        legs.push(Leg { heading, points });
    }
    let end = states.last().unwrap_or(&start);
    let reach = reach_path(scene, end);
    legs.push(Leg {
        heading: path_region(scene, end).frame.heading(),
        points: std::iter::once(at).chain(reach).collect(),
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

/// A sample rate is in (0, [`MAX_RATE_HZ`]] Hz.
pub fn check_rate(rate_hz: f64) -> Result<()> {
    if rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "the rate must be in (0, {MAX_RATE_HZ}] Hz, got {rate_hz}"
        )))
    }
}

/// Samples `legs` at `rate_hz` at the scene's arm speed and push height,
/// in the base frame of `pose`. Every waypoint is a sample; between two
/// waypoints the samples are 1/`rate_hz` apart.
pub fn trajectory(
    scene: &Scene,
    legs: &[Leg],
    pose: ShelfPose,
    rate_hz: f64,
) -> Result<Trajectory> {
    check_rate(rate_hz)?;
    let speed = scene.arm.speed;
    let z = pose.z + scene.arm.push_height_for(scene.object_height);
    let mut samples: Vec<Sample> = Vec::new();
    let mut t = 0.0;
    let mut put = |t: f64, p: DVec2, heading: DVec2, waypoint: bool| {
        let q = pose.to_base(p);
        let yaw = pose.yaw + heading.y.atan2(heading.x);
        samples.push(Sample {
            t,
            x: q.x,
            y: q.y,
            z,
            yaw,
            waypoint,
        });
    };
    let dt = 1.0 / rate_hz;
    for (i, leg) in legs.iter().enumerate() {
        if let (0, Some(&home)) = (i, leg.points.first()) {
            put(0.0, home, leg.heading, true);
        }
        for seg in leg.points.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let length = a.distance(b);
            if length < 1e-12 {
                continue;
            }
            let duration = length / speed;
            // Samples strictly inside the segment, then its end exactly; a
            // sample within a millionth of a period of the end is the end.
            let inside = ((duration / dt - 1e-6).ceil() as usize).saturating_sub(1);
            for k in 1..=inside {
                let s = k as f64 * dt / duration;
                put(t + k as f64 * dt, a.lerp(b, s), leg.heading, false);
            }
            t += duration;
            put(t, b, leg.heading, true);
        }
    }
    Ok(Trajectory {
        shelf_pose: pose,
        speed,
        rate_hz,
        duration_s: t,
        samples,
    })
}
