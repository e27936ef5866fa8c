//! Planners: the paper's PHIA and PHIS, the baselines OOA, OOA-pick, GRTC
//! and random, the improved-primitive searches PHIA+ and PHIS+, their
//! robust versions, and PHIM's Monte-Carlo tree search.
//!
//! They share one small interface, [`Planner`], with [`Budget`]s that stop a
//! solve and a [`Status`] for outcomes that are not errors.

mod action;
mod belief;
mod episode;
mod greedy;
mod grtc;
mod ooa_pick;
mod phim;
mod phis;
mod plans;
mod primitives;
mod rating;
mod rejection;
mod robust;
mod rphia;
mod shortcut;
mod spec;
mod transition;
pub mod verify;

pub use action::{Action, Primitive};
pub use greedy::{Greedy, GreedyRule};
pub use grtc::Grtc;
pub use ooa_pick::OoaPick;
pub use phim::{EdgeStats, EndState, PhimParams, PhimSearch, puct, reward};
pub use phis::PhisSearch;
pub use primitives::{
    Candidate, PrimitiveSet, candidate_actions, pick_actions, pick_margins, pick_towards,
    robust_candidates, root_candidates,
};
pub(crate) use rejection::note;
pub use rejection::{Rejection, Rejections};
pub use robust::RobustParams;
pub use rphia::Rphia;
use spec::spec;
pub use spec::{
    Build, PlannerSpec, SearchFn, default_planners, is_lockstep, lockstep_search, planner_by_name,
    planner_names, planner_spec,
};
pub use transition::{Transition, judge};

use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::TopologyParams;
use crate::error::Result;
use crate::rules::Rules;
use crate::scene::Scene;
use crate::sim::{BackendKind, Job, Outcome, Simulator};
use crate::uncertainty::Uncertainty;

/// Every planner, in table order: the names the CLI, the library and
/// Python accept. Adding a planner is its `mod` line above, its row here,
/// and its own file. The robust ones and PHIM plan many particles at a
/// time and are asked for by name.
pub const PLANNERS: &[PlannerSpec] = &[
    spec(
        "phia",
        true,
        Build::Planner(|| Box::new(Greedy::new(GreedyRule::MinRadius, PrimitiveSet::Paper))),
    ),
    spec(
        "phis",
        true,
        Build::Search(|s, p, _| Box::new(PhisSearch::new(s, p, PrimitiveSet::Paper))),
    ),
    spec(
        "phia+",
        true,
        Build::Planner(|| Box::new(Greedy::new(GreedyRule::MinRadius, PrimitiveSet::Plus))),
    )
    .check_in_3d(),
    spec(
        "phis+",
        true,
        Build::Search(|s, p, _| Box::new(PhisSearch::new(s, p, PrimitiveSet::Plus))),
    )
    .check_in_3d(),
    spec("rphia", false, Build::Planner(|| Box::new(Rphia))).check_in_3d(),
    spec(
        "rphis",
        false,
        Build::Search(|s, p, _| Box::new(PhisSearch::robust(s, p))),
    )
    .check_in_3d(),
    spec(
        "phim",
        false,
        Build::Search(|s, p, b| Box::new(PhimSearch::new(s, p, b == BackendKind::Gpu))),
    ),
    spec(
        "ooa",
        true,
        Build::Planner(|| Box::new(Greedy::new(GreedyRule::OneObject, PrimitiveSet::Paper))),
    ),
    spec("ooa-pick", false, Build::Planner(|| Box::new(OoaPick))),
    spec("grtc", true, Build::Planner(|| Box::new(Grtc::default()))),
    spec(
        "random",
        true,
        Build::Planner(|| Box::new(Greedy::new(GreedyRule::Random, PrimitiveSet::Paper))),
    ),
];

/// Limits that stop a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Wall-clock planning time.
    pub time: Duration,
    /// Most search nodes to expand.
    pub max_nodes: usize,
    /// Most pushes in a plan.
    pub max_depth: usize,
}

impl Default for Budget {
    fn default() -> Self {
        Budget {
            time: Duration::from_secs(300),
            max_nodes: 5_000,
            max_depth: 12,
        }
    }
}

/// Settings every planner reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSettings {
    /// When to stop.
    pub budget: Budget,
    /// ν for the persistent radii.
    pub topology: TopologyParams,
    /// The rules a simulated push is judged by.
    pub rules: Rules,
    /// Seed of the planners that sample (GRTC, random, and the robust
    /// planners' particles).
    pub seed: u64,
    /// The noise the robust planners (`rphia`, `rphis`) plan against: the
    /// same model execution trials draw from.
    pub uncertainty: Uncertainty,
    /// The robust planners' tunables (`rphia`, `rphis`, and PHIM's
    /// validation).
    pub robust: RobustParams,
    /// How far beyond Π(X)'s edge (m) the improved planners (`phia+`,
    /// `phis+`, `rphia`, `rphis`) push the obstacles they clear before they
    /// call a configuration a goal; where no plan reaches that, they take
    /// one that meets the rule itself. The paper's planners use the rule.
    pub clearance: f64,
    /// PHIM's tunables.
    pub phim: PhimParams,
    /// Whether the improved and robust planners (`phia+`, `phis+`, `rphia`,
    /// `rphis`, `phim`) may pick obstacles off the shelf as well as push
    /// them, choosing by one cost ([`Action::cost`]): on by default, as
    /// docs/design.md has it (`--primitives push` turns it off). The
    /// paper's planners only push.
    pub picks: bool,
}

impl Default for PlanSettings {
    fn default() -> Self {
        PlanSettings {
            budget: Budget::default(),
            topology: TopologyParams::default(),
            rules: Rules::default(),
            seed: 0,
            uncertainty: Uncertainty::default(),
            robust: RobustParams::default(),
            clearance: 0.01,
            phim: PhimParams::default(),
            picks: true,
        }
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// A plan reaches the goal on the planner's own model.
    Solved,
    /// A budget ran out first.
    Budget,
    /// The planner has no way on: every branch failed.
    Infeasible,
}

/// A planner's answer.
#[derive(Clone, Debug)]
pub struct Plan {
    /// How the solve ended.
    pub status: Status,
    /// The pushes, in order (empty unless solved, or for a partial greedy plan).
    pub actions: Vec<Action>,
    /// Search nodes expanded.
    pub nodes_expanded: usize,
    /// Wall-clock planning time.
    pub planning_time: Duration,
    /// Simulated pushes the planner rejected, by reason.
    pub rejected: Rejections,
    /// The robust planners' estimate that the plan succeeds: the share of
    /// their particles it brings to the goal (`None` for the others).
    pub probability: Option<f64>,
    /// Search iterations (PHIM only).
    pub iterations: Option<usize>,
    /// Rollouts simulated (PHIM only).
    pub rollouts: Option<usize>,
    /// The share of 3D worlds the plan succeeds on, where it was checked in
    /// 3D before it was returned ([`verify::verified`]).
    pub probability_3d: Option<f64>,
}

/// One planning algorithm.
pub trait Planner: Send + Sync {
    /// The name used on the command line and in results.
    fn name(&self) -> &'static str;
    /// Plans a push sequence for `scene` from its initial configuration.
    fn plan(&self, scene: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Result<Plan>;
    /// [`Planner::plan`], with `past` plans not taken as goals: the search
    /// goes on to its next goal. `None` for a planner that has no next goal
    /// to go on to (the default).
    fn plan_past(
        &self,
        _scene: &Scene,
        _sim: &dyn Simulator,
        _settings: &PlanSettings,
        _past: &[Vec<Action>],
    ) -> Option<Result<Plan>> {
        None
    }
}

/// A search as a state machine, so a bench can put the batches of many
/// searches into one simulator call: [`Search::expand`], run its
/// [`Search::jobs`], hand the outcomes to [`Search::absorb`], until
/// `expand` finds no more work, then [`Search::finish`].
pub trait Search: Send {
    /// Prepares the next batch; its job count, 0 when the search is over.
    fn expand(&mut self) -> usize;
    /// The batch's jobs (they borrow the search).
    fn jobs(&self) -> Vec<Job<'_>>;
    /// The batch's outcomes in job order; `None` (or a missing one) is a job
    /// the time limit cut off.
    fn absorb(&mut self, outcomes: Vec<Option<Outcome>>);
    /// The plan.
    fn finish(self: Box<Self>) -> Plan;
    /// When its time limit runs out.
    fn deadline(&self) -> Instant;
    /// Sets the time it has used to `spent` (its share of a lock-step run,
    /// [`lockstep`]), the wall clock counting on from there: a search that
    /// waits on other searches' batches must not run out of time for it.
    fn charge(&mut self, spent: Duration);
    /// Makes the search pass over these plans as goals and go on to its
    /// next; false for a search that cannot (the default). Called before
    /// the first [`Search::expand`].
    fn pass_over(&mut self, _plans: &[Vec<Action>]) -> bool {
        false
    }
}

/// Runs one search to its end on `sim`, each batch cut off at its deadline.
pub fn drive_search(mut search: Box<dyn Search + '_>, sim: &dyn Simulator) -> Result<Plan> {
    while search.expand() > 0 {
        let outcomes = sim.run_within(&search.jobs(), search.deadline())?;
        search.absorb(outcomes);
    }
    Ok(search.finish())
}

/// What a lock-step run did: how many layers and rollouts, and how long the
/// simulator took of it (the rest is the searches' own CPU work).
#[derive(Clone, Copy, Debug, Default)]
pub struct LockstepStats {
    /// Simulator batches, one per layer across all searches.
    pub batches: usize,
    /// Candidate pushes simulated.
    pub rollouts: usize,
    /// Time spent inside [`Simulator::run`].
    pub simulator_time: Duration,
}

impl std::ops::AddAssign for LockstepStats {
    fn add_assign(&mut self, o: Self) {
        self.batches += o.batches;
        self.rollouts += o.rollouts;
        self.simulator_time += o.simulator_time;
    }
}

/// Runs many searches in lock-step: each round, the next batch of every
/// unfinished search (a PHIS layer, a PHIM iteration's step) goes to the
/// simulator as one call. The searches expand and absorb in parallel, so
/// the CPU side keeps up with a GPU.
///
/// A plan's `planning_time` is what its search cost: its own expanding and
/// absorbing, plus its share of each batch's simulator time by job count.
/// (Its wall time would be the whole run's, as it waits on every batch.)
/// That share is also what its time limit counts ([`Search::charge`]), so
/// a search stops where it would alone, however many share the run. The
/// searches expand in parallel, so these times can add up to more than the
/// run's wall time.
pub fn lockstep<'a>(
    mut searches: Vec<Box<dyn Search + 'a>>,
    sim: &dyn Simulator,
) -> Result<(Vec<Plan>, LockstepStats)> {
    let mut stats = LockstepStats::default();
    let mut spent = vec![Duration::ZERO; searches.len()];
    loop {
        let counts: Vec<usize> = searches
            .par_iter_mut()
            .zip(&mut spent)
            .map(|(search, spent)| {
                let t = Instant::now();
                search.charge(*spent);
                let c = search.expand();
                *spent += t.elapsed();
                c
            })
            .collect();
        let jobs: Vec<Job<'_>> = searches.iter().flat_map(|s| s.jobs()).collect();
        if jobs.is_empty() {
            break;
        }
        let started = Instant::now();
        let outcomes = sim.run(&jobs)?;
        let in_sim = started.elapsed();
        stats.simulator_time += in_sim;
        stats.batches += 1;
        stats.rollouts += jobs.len();
        for (spent, &c) in spent.iter_mut().zip(&counts) {
            *spent += in_sim.mul_f64(c as f64 / jobs.len() as f64);
        }
        drop(jobs);
        let mut outcomes = outcomes.into_iter().map(Some);
        let layers: Vec<Vec<Option<Outcome>>> = counts
            .iter()
            .map(|&c| outcomes.by_ref().take(c).collect())
            .collect();
        searches
            .par_iter_mut()
            .zip(&mut spent)
            .zip(layers)
            .filter(|(_, layer)| !layer.is_empty())
            .for_each(|((search, spent), layer)| {
                let t = Instant::now();
                search.charge(*spent);
                search.absorb(layer);
                *spent += t.elapsed();
            });
    }
    let plans = searches
        .into_iter()
        .zip(spent)
        .map(|(search, spent)| Plan {
            planning_time: spent,
            ..search.finish()
        })
        .collect();
    Ok((plans, stats))
}

/// A batch's outcomes, or `None` when the clock ran out before every job
/// finished: the one-push-at-a-time planners then stop on their budget.
pub(crate) fn run_by(
    sim: &dyn Simulator,
    jobs: &[Job],
    clock: &Clock,
) -> Result<Option<Vec<Outcome>>> {
    Ok(sim
        .run_within(jobs, clock.deadline())?
        .into_iter()
        .collect())
}

/// A time limit on a search's own time: the wall clock since it started,
/// or in lock-step ([`Clock::charge`]) the share [`lockstep`] charges it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Clock {
    start: Instant,
    /// Time charged before `start`.
    before: Duration,
    limit: Duration,
}

impl Clock {
    pub(crate) fn start(limit: Duration) -> Self {
        Clock {
            start: Instant::now(),
            before: Duration::ZERO,
            limit,
        }
    }

    /// Counts `spent` as all the time used so far, and the wall clock from
    /// now on.
    pub(crate) fn charge(&mut self, spent: Duration) {
        self.before = spent;
        self.start = Instant::now();
    }

    pub(crate) fn expired(&self) -> bool {
        self.elapsed() >= self.limit
    }

    pub(crate) fn deadline(&self) -> Instant {
        self.start + self.limit.saturating_sub(self.before)
    }

    pub(crate) fn elapsed(&self) -> Duration {
        self.before + self.start.elapsed()
    }
}

/// A stable per-scene seed, so sampling planners differ across scenes but
/// repeat across runs.
pub(crate) fn scene_seed(scene: &Scene, seed: u64) -> u64 {
    crate::hash::fnv1a(crate::hash::FNV_OFFSET ^ seed, scene.name.as_bytes())
}
