use crate::analysis::Analysis;
use crate::planner::action::{Action, Primitive};
use crate::push::{Direction, cluster_push, sweep, sweep_at_depth};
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
        let deep = rect.max.x + scene.object_radius;
        for dir in [Direction::Up, Direction::Down] {
            let mut p = push.clone();
            p.direction = dir;
            if dir != push.direction {
                p.waypoints = sweep(scene, &analysis.region, &rect, dir);
                out.push(Action::from_push(
                    p.clone(),
                    Primitive::ReverseSweep,
                    heading,
                ));
            }
            p.waypoints = sweep_at_depth(scene, &analysis.region, &rect, dir, deep);
            out.push(Action::from_push(p, Primitive::DeepSweep, heading));
        }
    }
    out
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
