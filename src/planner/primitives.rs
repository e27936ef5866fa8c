use crate::analysis::Analysis;
use crate::geometry::pick::{NoPick, Pick, PickMargins, in_the_lane, plan_pick_with};
use crate::geometry::walls::WALL_CLEARANCE;
use crate::planner::action::{Action, Primitive};
use crate::push::{Direction, Margins, SweepAt, cluster_push, paper_reach};
use crate::scene::{Config, Scene};
use crate::uncertainty::Uncertainty;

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
    candidates(scene, config, analysis, set, &[Margins::default()])
}

/// The plus set, and every sweep of it again with each of `extra` margins:
/// the candidates of the robust planners, whose arm misses its waypoints and
/// whose cylinders are not quite where they are seen. With no extra
/// margins, the plus set itself.
pub fn robust_candidates(
    scene: &Scene,
    config: &Config,
    analysis: &Analysis,
    extra: &[Margins],
) -> Vec<Action> {
    let margins: Vec<Margins> = std::iter::once(Margins::default())
        .chain(extra.iter().copied())
        .collect();
    candidates(scene, config, analysis, PrimitiveSet::Plus, &margins)
}

fn candidates(
    scene: &Scene,
    config: &Config,
    analysis: &Analysis,
    set: PrimitiveSet,
    margins: &[Margins],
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
        for &c in &margins[1..] {
            let mut p = push.clone();
            let reach = paper_reach(scene, &analysis.region, &rect);
            p.waypoints = SweepAt {
                scene,
                region: &analysis.region,
                rect: &rect,
                dir: p.direction,
                reach,
                m: c,
            }
            .full();
            out.push(Action::from_push(p, Primitive::Sweep, heading));
        }
        for &m in margins {
            plus_primitives(scene, analysis, &push, m, &mut out);
        }
    }
    // Where the cluster lies well short of the target, the deep and the
    // paper depth are one depth: keep one of each arm path.
    let mut unique: Vec<Action> = Vec::with_capacity(out.len());
    for a in out {
        if !unique.iter().any(|u| same_path(&u.waypoints, &a.waypoints)) {
            unique.push(a);
        }
    }
    unique
}

/// The improved primitives for one cluster push, with `margins`.
fn plus_primitives(
    scene: &Scene,
    analysis: &Analysis,
    push: &crate::push::Push,
    margins: Margins,
    out: &mut Vec<Action>,
) {
    let heading = analysis.region.frame.heading();
    let rect = push.rect;
    let region = &analysis.region;
    let shallow = paper_reach(scene, region, &rect);
    let deep = rect.max.x + scene.object_radius;
    for dir in [Direction::Up, Direction::Down] {
        let mut p = push.clone();
        p.direction = dir;
        let at = |reach| SweepAt {
            scene,
            region,
            rect: &rect,
            dir,
            reach,
            m: margins,
        };
        let mut add = |primitive, waypoints| {
            let mut q = p.clone();
            q.waypoints = waypoints;
            out.push(Action::from_push(q, primitive, heading));
        };
        if dir != push.direction {
            add(Primitive::ReverseSweep, at(shallow).full());
        }
        add(Primitive::DeepSweep, at(deep).full());
        // Each depth again, stopped short of the wall with room for the
        // group, and stopped once the group is just out of Π(X).
        for depth in [shallow, deep] {
            let most = push.objects.len().clamp(1, 3);
            for k in std::iter::once(1).chain((most > 1).then_some(most)) {
                if let Some(w) = at(depth).leaving_room(k) {
                    add(Primitive::RoomSweep, w);
                }
            }
            if let Some(w) = at(depth).short() {
                add(Primitive::ShortSweep, w);
            }
        }
    }
}

/// A pick of each obstacle to clear that the tool can take, or where one
/// has no lane in, of what stands in its way ([`pick_towards`]): what the
/// mixed planners add to their pushes (`PlanSettings::picks`), with the
/// margins [`pick_margins`] gives for `noise`.
pub fn pick_actions(
    scene: &Scene,
    config: &Config,
    analysis: &Analysis,
    noise: &Uncertainty,
) -> Vec<Action> {
    let m = pick_margins(noise);
    let mut picked: Vec<Pick> = Vec::new();
    for &i in &analysis.blockers {
        if let Some(p) = pick_towards(scene, config, i, m)
            .filter(|p| picked.iter().all(|q| q.object != p.object))
        {
            picked.push(p);
        }
    }
    picked.into_iter().map(Action::from_pick).collect()
}

/// The margins of a pick told of `noise` (none for the exact world): its
/// lane as many actuation deviations further off the walls as the robust
/// sweeps keep (`MARGIN_SIGMAS` in planner/belief.rs), and its grasp deep
/// enough for a face `GRASP_SIGMAS` deviations of the
/// cylinder against the arm (pose and actuation noise together) further
/// along the lane than seen.
pub fn pick_margins(noise: &Uncertainty) -> PickMargins {
    PickMargins {
        wall: Margins::default().wall + super::belief::MARGIN_SIGMAS * noise.actuation,
        along: super::belief::GRASP_SIGMAS * noise.pose.hypot(noise.actuation),
    }
}

/// The pick that clears the way to obstacle `blocker`: its own with the
/// margins `m`, or with the rule's 1 mm off the walls where only that
/// fits; where it has no lane in, the pick of the first cylinder in its
/// straight lane that the tool can take, which may open one.
pub fn pick_towards(
    scene: &Scene,
    config: &Config,
    blocker: usize,
    m: PickMargins,
) -> Option<Pick> {
    let near_walls = PickMargins {
        wall: WALL_CLEARANCE,
        ..m
    };
    let pick = |i: usize| {
        plan_pick_with(scene, config, i, m)
            .or_else(|_| plan_pick_with(scene, config, i, near_walls))
    };
    match pick(blocker) {
        Err(NoPick::NoLane) => in_the_lane(scene, config, blocker)
            .into_iter()
            .find_map(|j| pick(j).ok()),
        p => p.ok(),
    }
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
