//! Everything the planners see of one configuration: Π(X), its H0 diagram,
//! the persistent and candidate radii, and the paper push for each radius.

use glam::DVec2;
use serde::Serialize;

use crate::push::{Push, cluster_push};
use crate::reach::reach_blockers;
use crate::region::{PathRegion, Tilt, path_region};
use crate::scene::{Config, Scene};
use crate::topology::{candidate_radii, h0_deaths, persistent_radii};

/// Tunables of the topology, with the defaults of docs/design.md.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TopologyParams {
    /// Persistence margin ν (m).
    pub nu: f64,
}

impl Default for TopologyParams {
    fn default() -> Self {
        TopologyParams { nu: 0.015 }
    }
}

/// The topological picture of one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// Π(X) and the obstacles in it.
    pub region: PathRegion,
    /// The obstacles to clear: Π(X)'s, or, when Π(X) is empty but the straight
    /// reach still collides, the obstacles it collides with (a disc just
    /// outside the band by its centre can still touch the arm).
    pub blockers: Vec<usize>,
    /// Finite H0 deaths of the region's obstacles, ascending.
    pub deaths: Vec<f64>,
    /// R_ν.
    pub persistent: Vec<f64>,
    /// R_{ν,h}.
    pub candidates: Vec<f64>,
}

impl Analysis {
    /// Runs Algorithm 1 and the H0 computation on `config`.
    pub fn new(scene: &Scene, config: &Config, params: &TopologyParams) -> Self {
        let region = path_region(scene, config);
        let blockers = if region.obstacles.is_empty() {
            reach_blockers(scene, config)
        } else {
            region.obstacles.clone()
        };
        Self::of(scene, config, params, region, blockers)
    }

    /// As [`Analysis::new`], with `blockers` the obstacles to clear: what
    /// a robust planner pushes when its nominal meets the rule and too few
    /// of its particles do (`Belief::analysis` in `src/planner/belief.rs`).
    pub fn clearing(
        scene: &Scene,
        config: &Config,
        params: &TopologyParams,
        blockers: Vec<usize>,
    ) -> Self {
        Self::of(scene, config, params, path_region(scene, config), blockers)
    }

    /// The H0 picture of `blockers`, with `region` the configuration's Π(X).
    fn of(
        scene: &Scene,
        config: &Config,
        params: &TopologyParams,
        region: PathRegion,
        blockers: Vec<usize>,
    ) -> Self {
        let points: Vec<DVec2> = blockers.iter().map(|&i| config.obstacles[i]).collect();
        let deaths = h0_deaths(&points);
        let persistent = persistent_radii(&deaths, params.nu);
        let candidates = candidate_radii(&persistent, scene.min_gap());
        Analysis {
            region,
            blockers,
            deaths,
            persistent,
            candidates,
        }
    }

    /// The radii a planner may push with: R_{ν,h}, or the whole region
    /// (`None`) when that is empty.
    pub fn radii(&self) -> Vec<Option<f64>> {
        if self.candidates.is_empty() {
            vec![None]
        } else {
            self.candidates.iter().map(|&r| Some(r)).collect()
        }
    }

    /// The paper push for every radius of [`Analysis::radii`]; empty when
    /// there is nothing to clear.
    pub fn pushes(&self, scene: &Scene, config: &Config) -> Vec<Push> {
        if self.blockers.is_empty() {
            return Vec::new();
        }
        self.radii()
            .into_iter()
            .filter_map(|r| cluster_push(scene, config, &self.region, &self.blockers, r))
            .collect()
    }
}

/// What `phpush inspect --json` prints for one scene: Π(X), the H0
/// diagram, the radii and every candidate paper push.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inspection {
    /// The scene file, as given.
    pub scene: String,
    /// Π(X).
    pub path_region: RegionReport,
    /// Finite H0 deaths of the blockers, ascending (m).
    pub h0_deaths: Vec<f64>,
    /// R_ν (m).
    pub persistent_radii: Vec<f64>,
    /// R_{ν,h} (m).
    pub candidate_radii: Vec<f64>,
    /// The paper push of every candidate radius.
    pub pushes: Vec<PushReport>,
    /// Whether the scene's tool can pick each obstacle to clear, and how.
    pub picks: Vec<PickReport>,
}

/// Whether one obstacle can be picked, in an [`Inspection`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PickReport {
    /// The obstacle.
    pub object: usize,
    /// The tool tried (the scene's `arm.tool`).
    pub tool: crate::scene::Tool,
    /// The lane's angle off straight in (degrees, towards the N wall
    /// positive); absent when it cannot be picked.
    pub lane_deg: Option<f64>,
    /// The room beside it across the straight lane, S side then N (m).
    pub room: [f64; 2],
    /// Why it cannot be picked; absent when it can.
    pub refused: Option<String>,
    /// The cylinders in its straight lane, nearest the opening first: what
    /// a mixed planner may pick off first where it has no lane in.
    pub in_the_lane: Vec<usize>,
}

/// Π(X) in an [`Inspection`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RegionReport {
    /// The region's angle from the shelf's depth axis (rad).
    pub angle: f64,
    /// Which way it is tilted.
    pub tilt: Tilt,
    /// The obstacles whose centres lie in it.
    pub obstacles: Vec<usize>,
    /// Its corners (shelf frame, m).
    pub polygon: [[f64; 2]; 4],
}

/// A candidate push in an [`Inspection`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PushReport {
    /// Its radius r (m; `None`: the whole region).
    pub radius: Option<f64>,
    /// The obstacles it aims at.
    pub objects: Vec<usize>,
    /// The circumscribed rectangle, `[min x, min y, max x, max y]` in Π(X)'s frame (m).
    pub rect: [f64; 4],
    /// The sweep's direction.
    pub direction: crate::push::Direction,
    /// Tip waypoints (shelf frame, m).
    pub waypoints: Vec<[f64; 2]>,
}

impl Inspection {
    /// Analyses `scene`'s start configuration.
    pub fn new(scene_file: &str, scene: &Scene, params: &TopologyParams) -> Self {
        let config = scene.config();
        let an = Analysis::new(scene, &config, params);
        let pushes = an.pushes(scene, &config);
        Inspection {
            scene: scene_file.to_string(),
            path_region: RegionReport {
                angle: an.region.angle(),
                tilt: an.region.tilt,
                obstacles: an.region.obstacles.clone(),
                polygon: an.region.polygon().map(|p| [p.x, p.y]),
            },
            h0_deaths: an.deaths,
            persistent_radii: an.persistent,
            candidate_radii: an.candidates,
            pushes: pushes
                .into_iter()
                .map(|p| PushReport {
                    radius: p.radius,
                    objects: p.objects,
                    rect: p.rect.to_array(),
                    direction: p.direction,
                    waypoints: p.waypoints.iter().map(|w| [w.x, w.y]).collect(),
                })
                .collect(),
            picks: an
                .blockers
                .iter()
                .map(|&i| {
                    let (s, n) = crate::geometry::pick::side_room(scene, &config, i);
                    let pick = crate::geometry::pick::plan_pick(scene, &config, i);
                    PickReport {
                        object: i,
                        tool: scene.arm.tool,
                        lane_deg: pick
                            .as_ref()
                            .ok()
                            .map(|p| p.heading.y.atan2(p.heading.x).to_degrees()),
                        room: [s, n],
                        refused: pick.err().map(|e| e.to_string()),
                        in_the_lane: crate::geometry::pick::in_the_lane(scene, &config, i),
                    }
                })
                .collect(),
        }
    }
}
