use crate::analysis::Analysis;
use crate::planner::action::{Action, Primitive};
use crate::push::TARGET_STANDOFF;
use crate::push::{
    Direction, Push, cluster_push, short_sweep, sweep, sweep_at_depth, sweep_leaving_room,
};
use crate::scene::{Config, Scene};

/// Which pushes a planner may choose among.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PrimitiveSet {
    /// The paper's sweep only, one per candidate radius (the reference).
    Paper,
    /// The paper's sweep plus the improved primitives.
    Plus,
}

/// Every candidate action for `config`: one paper sweep per radius of
/// R_{ν,h} (or the whole region), and with [`PrimitiveSet::Plus`] the extra
/// primitives beside them.
pub fn candidate_actions(
    scene: &Scene,
    config: &Config,
    analysis: &Analysis,
    set: PrimitiveSet,
) -> Vec<Action> {
    let heading = analysis.region.frame.heading();
    let mut out = Vec::new();
    for push in analysis.pushes(scene, config) {
        let rect = push.rect;
        let paper = Action::from_push(push.clone(), Primitive::Sweep, heading);
        out.push(paper);
        if set == PrimitiveSet::Paper {
            continue;
        }
        let (a, r) = (scene.arm.radius, scene.object_radius);
        let shallow =
            (rect.max.x + r).min(analysis.region.target_local.x - (r + a + TARGET_STANDOFF));
        let deep = rect.max.x + r;
        for dir in [Direction::Up, Direction::Down] {
            let mut p = push.clone();
            p.direction = dir;
            let depths = if dir == push.direction {
                vec![(Primitive::DeepSweep, deep)]
            } else {
                vec![
                    (Primitive::ReverseSweep, shallow),
                    (Primitive::DeepSweep, deep),
                ]
            };
            for (primitive, depth) in depths {
                if primitive == Primitive::ReverseSweep {
                    p.waypoints = sweep(scene, &analysis.region, &rect, dir);
                } else {
                    p.waypoints = sweep_at_depth(scene, &analysis.region, &rect, dir, depth);
                }
                out.push(Action::from_push(p.clone(), primitive, heading));
            }
            // Each depth again, stopped short of the wall with room for the group.
            for depth in [shallow, deep] {
                out.extend(leaving_room(scene, analysis, &p, dir, depth, heading));
                if let Some(w) = short_sweep(scene, &analysis.region, &rect, dir, depth) {
                    let mut q = p.clone();
                    q.waypoints = w;
                    out.push(Action::from_push(q, Primitive::ShortSweep, heading));
                }
            }
        }
    }
    // Where the cluster lies well short of the target, the deep and the
    // paper depth are one depth: keep one of each arm path.
    let mut seen = Vec::<&[glam::DVec2]>::new();
    let keep: Vec<bool> = out
        .iter()
        .map(|a| {
            let dup = seen.iter().any(|w| same_path(w, &a.waypoints));
            if !dup {
                seen.push(&a.waypoints);
            }
            !dup
        })
        .collect();
    let mut keep = keep.into_iter();
    out.retain(|_| keep.next().unwrap_or(true));
    out
}

/// The sweep of `push` at `depth` towards `dir`, stopped with room for one
/// row of the group against the wall, and for as many rows as it has
/// objects (up to three): the simulator judges which, if any, clears Π(X)
/// without a jam.
fn leaving_room(
    scene: &Scene,
    analysis: &Analysis,
    push: &Push,
    dir: Direction,
    depth: f64,
    heading: glam::DVec2,
) -> Vec<Action> {
    let mut rows = vec![1, push.objects.len().clamp(1, 3)];
    rows.dedup();
    rows.into_iter()
        .filter_map(|k| {
            let waypoints = sweep_leaving_room(scene, &analysis.region, &push.rect, dir, depth, k)?;
            let mut p = push.clone();
            p.direction = dir;
            p.waypoints = waypoints;
            Some(Action::from_push(p, Primitive::RoomSweep, heading))
        })
        .collect()
}

/// Two arm paths within a micrometre of each other, waypoint by waypoint.
fn same_path(a: &[glam::DVec2], b: &[glam::DVec2]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.distance(*q) < 1e-6)
}

/// The paper sweep at one radius (`None`: the whole region).
pub fn sweep_at(
    scene: &Scene,
    config: &Config,
    analysis: &Analysis,
    radius: Option<f64>,
) -> Option<Action> {
    let heading = analysis.region.frame.heading();
    cluster_push(scene, config, &analysis.region, &analysis.blockers, radius)
        .map(|p| Action::from_push(p, Primitive::Sweep, heading))
}

/// One candidate push from a scene's initial configuration.
#[derive(Clone, Debug)]
pub struct Candidate<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Its initial configuration.
    pub start: Config,
    /// The push.
    pub action: Action,
}

impl Candidate<'_> {
    /// The simulator job of this push.
    pub fn job(&self) -> crate::sim::Job<'_> {
        self.action.job(self.scene, &self.start)
    }
}

/// Every candidate push (the plus set) at the root of every scene: the
/// workload of the simulator benchmarks and parity tests.
pub fn root_candidates(scenes: &[Scene]) -> Vec<Candidate<'_>> {
    let params = crate::analysis::TopologyParams::default();
    scenes
        .iter()
        .flat_map(|scene| {
            let start = scene.config();
            let an = Analysis::new(scene, &start, &params);
            candidate_actions(scene, &start, &an, PrimitiveSet::Plus)
                .into_iter()
                .map(|action| Candidate {
                    scene,
                    start: start.clone(),
                    action,
                })
                .collect::<Vec<_>>()
        })
        .collect()
}
