//! PHIM (after Vieira et al., arXiv 2210.01283): Monte-Carlo tree search
//! over the improved primitive set, one phase a file: the tree
//! (`tree.rs`), the rollouts (`rollout.rs`), the validation
//! (`validation.rs`), and the search that steps through them (`search.rs`).

#[cfg(test)]
mod fixtures;
mod params;
mod rollout;
mod search;
mod tree;
mod validation;

pub use params::{EdgeStats, EndState, PhimParams, puct, reward};

use std::collections::{HashMap, HashSet};

use glam::DVec2;

use super::belief::{Model, particle_seeds};
use super::phis::PhisSearch;
use super::plans::{arm_path, leave_one_out, state_key, with_reach};
use super::rating::NominalRating;
use super::{
    Action, Clock, Plan, PlanSettings, PrimitiveSet, Rejections, Search, Status, Transition,
    candidate_actions, judge, note, pick_actions,
};
use crate::analysis::Analysis;
use crate::reach::{home, is_goal_with, reach_blockers};
use crate::region::path_region_with;
use crate::scene::{Config, Scene};
use crate::sim::{Job, Outcome, PhysicsDraw};
use crate::uncertainty::{NoiseSeeds, Stream};

#[derive(Clone, Debug)]
struct Node {
    state: Config,
    parent: Option<usize>,
    action: Option<Action>,
    depth: usize,
    /// Arm path length so far (m).
    cost: f64,
    at: DVec2,
    children: Vec<usize>,
    expanded: bool,
    stats: EdgeStats,
    /// Blockers left (Π(X) by the rule, or the reach's).
    blockers: usize,
    /// Blockers left with the clearance.
    wide: usize,
    /// A nominal goal: not expanded.
    goal: bool,
}

/// One simulator job the search owns until its outcome comes back; its
/// start is shared by every candidate pushed from the same configuration.
struct Work {
    /// Index into [`PhimSearch::starts`].
    start: usize,
    path: Vec<DVec2>,
    heading: DVec2,
    grasp: Option<crate::sim::Grasp>,
}

/// A leaf being expanded this iteration: its candidates, in work order.
struct Expanding {
    leaf: usize,
    actions: Vec<Action>,
}

/// Expansions in flight, with the priors of their candidates.
type Expansions = Vec<(Expanding, Vec<f64>)>;

/// A rollout in flight.
struct Rollout {
    /// The tree node the reward is backed up from.
    node: usize,
    /// The leaf whose iteration this is (its path holds the virtual loss).
    leaf: usize,
    state: Config,
    /// The physics of the rollout's world: its particle's, under noise.
    physics: PhysicsDraw,
    cost: f64,
    at: DVec2,
    depth: usize,
    steps: usize,
    actions: Vec<Action>,
    /// The state after each of `actions`.
    states: Vec<Config>,
    /// The first step replays the child's push on a particle.
    replay: Option<Action>,
    /// That replay has run.
    replayed: bool,
    failed: bool,
    done: bool,
    /// Candidates of the step in flight.
    trying: Vec<Action>,
    /// This rollout's particle draws.
    rng: rand_chacha::ChaCha8Rng,
}

/// A plan found, with what ranks it.
#[derive(Clone, Debug)]
struct Found {
    actions: Vec<Action>,
    /// The nominal state the search recorded after each push.
    states: Vec<Config>,
    clear: bool,
    cost: f64,
}

impl Found {
    fn rating(&self) -> NominalRating {
        NominalRating {
            clear: self.clear,
            pushes: self.actions.len(),
            cost: self.cost,
        }
    }

    fn rank(&self, o: &Found) -> std::cmp::Ordering {
        self.rating().order(&o.rating())
    }

    fn better_than(&self, o: &Found) -> bool {
        self.rank(o).is_lt()
    }
}

/// A validated plan's particles: replayed, at the goal by the rule, and at
/// the goal with Π(X) clear by the clearance.
#[derive(Clone, Copy, Debug, Default)]
struct Share {
    particles: usize,
    rule: usize,
    clear: usize,
}

/// A plan replayed on one particle at the end.
struct Check {
    plan: usize,
    state: Config,
    /// The physics of the particle's world.
    physics: PhysicsDraw,
    step: usize,
    failed: bool,
    /// The nominal world, without noise.
    exact: bool,
    /// A plan found with one push left out ([`PhimSearch::shortened`]).
    variant: bool,
    rng: rand_chacha::ChaCha8Rng,
    /// The state after each push so far (kept in the nominal world only: a
    /// shortened plan's recorded states are these).
    states: Vec<Config>,
}

enum Phase {
    Select,
    Expand(Expansions),
    Rollout(Vec<Rollout>),
    Validate(Vec<Check>),
    Done,
}

/// PHIM (after Vieira et al., arXiv 2210.01283): Monte-Carlo tree search
/// over the pushes of the improved primitive set at every r in R_{ν,h},
/// guided by the persistence diagram, on leaf-parallel simulator batches.
///
/// Each iteration selects [`PhimParams::batch`] leaves by PUCT with virtual
/// loss, simulates every candidate push of each as one batch (the leaves'
/// children), then rolls out from the best child of each by the greedy
/// `phia+` rule ([`PhimParams::rollout_depth`] pushes, each step one
/// batch), and backs the rollout's reward ([`reward`]) up the path. Under
/// uncertainty the candidates also hold `rphis`'s sweeps with wider margins,
/// and every rollout runs in its own particle (the child's push replayed
/// from a noisy copy of its parent, with actuation noise), so a node's value
/// estimates its chance of success; the best plans found, and their
/// variants with one push left out ([`PhimParams::shorten`]), are then
/// replayed on [`crate::planner::RobustParams::particles`] worlds each, the nominal one
/// first, and the likeliest that works in the nominal world is returned (the
/// fewest pushes within [`PhimParams::fewer_pushes_within`] particles of
/// it), with its probability. A
/// plan's share there is of the particles that reach the goal by every rule
/// but the walls, times the chance that its arm keeps off the walls under
/// the actuation noise ([`crate::walls::wall_survival`]), which is known
/// exactly and so is not left to the draws. When none
/// works there, the likeliest is returned with status infeasible. The
/// plan `phis+` makes, told of the same noise, is searched first on the
/// same batches and replayed with them ([`PhimParams::seed_with_phis`]).
///
/// PHIM plans against at least [`PhimParams::noise_floor`] even when no
/// noise is given: its 2D model is not the world.
///
/// The prior of a push at radius r is the persistence of the clustering it
/// pushes: the length of the radius interval over which CC(X, r) stays as
/// it is (the gap from r to the next H0 death; the essential class, r past
/// every death, gets the largest finite death), shared equally by the
/// primitives at that radius. Well-separated clusters are tried first.
///
/// The search is a state machine ([`Search`]), so a bench can put the
/// batches of many scenes into one simulator call.
pub struct PhimSearch<'a> {
    scene: &'a Scene,
    settings: PlanSettings,
    params: PhimParams,
    batch: usize,
    model: Model,
    seeds: NoiseSeeds,
    clock: Clock,
    nodes: Vec<Node>,
    phase: Phase,
    work: Vec<Work>,
    /// The start configurations of `work`'s jobs, one per configuration,
    /// with the physics of the world each is in.
    starts: Vec<(Config, PhysicsDraw)>,
    root_blockers: usize,
    found: Vec<Found>,
    best: Option<usize>,
    iterations: usize,
    since_better: usize,
    rollouts: usize,
    budget_hit: bool,
    rejected: Rejections,
    /// Share of particles the chosen plan brought to the goal.
    probability: Option<f64>,
    chosen: Option<usize>,
    /// The chosen plan fails in the nominal world (no validated plan
    /// works there): returned as the likeliest, not as a solution.
    chosen_fails: bool,
    done_at: Option<std::time::Duration>,
    reached: HashSet<Vec<[i64; 2]>>,
    /// The `phis+` search of [`PhimParams::seed_with_phis`] while it runs.
    warm: Option<Box<PhisSearch<'a>>>,
    /// Its plan, replayed with the tree's best in the validation.
    warm_plan: Option<Found>,
}

fn blockers(scene: &Scene, c: &Config, clearance: f64) -> usize {
    let region = path_region_with(scene, c, clearance).obstacles.len();
    if region > 0 {
        region
    } else {
        reach_blockers(scene, c).len()
    }
}
