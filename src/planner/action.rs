use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::geometry::pick::Pick;
use crate::push::{Direction, Push};
use crate::scene::{Arm, Config, Scene};
use crate::sim::{Grasp, Job, PhysicsDraw, polyline_length};

/// Which primitive an action uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Primitive {
    /// The paper's sweep (Algorithm 3).
    Sweep,
    /// The paper's sweep in the direction the rule did not pick.
    ReverseSweep,
    /// The sweep inserted past the cluster's deepest centre instead of
    /// stopping short of the target: it clears obstacles beside the target,
    /// at the risk (judged by the simulator) of nudging the target.
    DeepSweep,
    /// A sweep (paper depth or deep) stopped short of the wall it heads for,
    /// leaving room for the swept group packed against that wall: the paper's
    /// sweep ends 1 mm off the wall, and jams what it carries there.
    RoomSweep,
    /// A sweep (paper depth or deep) stopped once the cylinders it pushes
    /// are just past Π(X)'s far edge, so it drives them no further into the
    /// cylinders or the wall beyond.
    ShortSweep,
    /// A straight push of one object towards a sampled goal (GRTC).
    Straight,
    /// Reach along a lane to one obstacle, close the tool on it, draw it
    /// out and set it down outside the shelf.
    Pick,
}

/// One push as planned: the arm's tip waypoints and what it aims to move.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// The primitive.
    pub primitive: Primitive,
    /// The persistent radius used, if any (`None`: the whole region, or no PH).
    pub radius: Option<f64>,
    /// Scene indices of the obstacles the push aims at.
    pub objects: Vec<usize>,
    /// Sweep direction, for sweeps.
    pub direction: Option<Direction>,
    /// Tip waypoints in the shelf frame, starting and ending outside the shelf.
    pub waypoints: Vec<DVec2>,
    /// Unit heading of the arm link during the push.
    pub heading: DVec2,
    /// A pick's grasp: the waypoint where the tool closes and on what;
    /// `None` for a push.
    pub grasp: Option<Grasp>,
}

impl Action {
    /// An action from a paper push, with the arm pointing along `heading`.
    pub fn from_push(push: Push, primitive: Primitive, heading: DVec2) -> Self {
        Action {
            primitive,
            radius: push.radius,
            objects: push.objects,
            direction: Some(push.direction),
            waypoints: push.waypoints,
            heading,
            grasp: None,
        }
    }

    /// A pick as an action.
    pub fn from_pick(pick: Pick) -> Self {
        Action {
            primitive: Primitive::Pick,
            radius: None,
            objects: vec![pick.object],
            direction: None,
            waypoints: pick.waypoints,
            heading: pick.heading,
            grasp: Some(pick.grasp),
        }
    }

    /// Arm path length of this action when the arm starts at `from` (m).
    pub fn path_length(&self, from: DVec2) -> f64 {
        let first = self.waypoints.first().copied().unwrap_or(from);
        from.distance(first) + polyline_length(&self.waypoints)
    }

    /// What this action costs from `from`, as arm travel (m): its path,
    /// and for a pick the tool's closing and opening, each `arm.grasp_time`
    /// of travel at `arm.speed`. The one cost pushes and picks are compared
    /// by; over `arm.speed` it is execution time.
    pub fn cost(&self, from: DVec2, arm: &Arm) -> f64 {
        let tool = if self.grasp.is_some() {
            2.0 * arm.grasp_time * arm.speed
        } else {
            0.0
        };
        self.path_length(from) + tool
    }

    /// Where the arm is after this action.
    pub fn end(&self, from: DVec2) -> DVec2 {
        self.waypoints.last().copied().unwrap_or(from)
    }

    /// The simulator job of this action from `start`.
    pub fn job<'a>(&'a self, scene: &'a Scene, start: &'a Config) -> Job<'a> {
        Job {
            scene,
            start,
            path: &self.waypoints,
            heading: self.heading,
            physics: PhysicsDraw::NOMINAL,
            grasp: self.grasp,
        }
    }
}
