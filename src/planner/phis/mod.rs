//! PHIS (Algorithm 5) and robust PHIS as one search, one part a file:
//! the search and its layers (`search.rs`), the goal test and answers
//! (`goal.rs`), the bound on the path left (`floor.rs`) and `rphis`' beam
//! (`beam.rs`).

mod beam;
#[cfg(test)]
mod fixtures;
mod floor;
mod goal;
mod search;

use floor::ReachFloor;

use glam::DVec2;

use super::belief::{Belief, Model, particle_seeds};
use super::plans::{state_key, with_reach};
use super::rating::{PUSH_TRUST, Rating, Tier};
use super::shortcut::{self, Shortcut};
use super::{
    Action, Clock, Plan, PlanSettings, Primitive, PrimitiveSet, Search, Status, Transition, judge,
};
use crate::analysis::Analysis;
use crate::push::Direction;
use crate::reach::home;
use crate::scene::Scene;
use crate::sim::{Job, Outcome};
use crate::uncertainty::{NoiseSeeds, Stream};
use crate::walls::outside_x;

#[derive(Clone, Debug)]
struct Node {
    belief: Belief,
    /// Arm path length so far (m).
    cost: f64,
    /// Where the arm is.
    at: DVec2,
    parent: Option<usize>,
    action: Option<Action>,
    depth: usize,
    /// The number of the candidate push that made it (the root's is 0),
    /// which seeds its pushes' actuation noise: unlike its place among
    /// the nodes, it does not depend on which of its siblings were
    /// simulated.
    id: u64,
    /// [`Belief::progress`], kept so each child compares against it
    /// without recomputing its parent's region and reach.
    progress: [f64; 3],
}

/// A candidate push of a node, its path on each of the node's alive
/// particles, and the outcomes simulated so far. A robust search screens:
/// it simulates a candidate on its node's first particle, and on the others
/// only if that broke no rule, so pushes that fail outright cost one
/// rollout, not K.
#[derive(Clone, Debug)]
struct Pending {
    node: usize,
    /// The candidates' count when it was made: the order the search made them in.
    id: u64,
    /// The arm path to its child (m).
    cost: f64,
    /// Where the arm is after it.
    end: DVec2,
    action: Action,
    paths: Vec<Vec<DVec2>>,
    done: Vec<Outcome>,
}

impl Pending {
    /// The particles to simulate this round: the first, then the rest.
    fn wanted(&self) -> std::ops::Range<usize> {
        if self.done.is_empty() {
            0..1
        } else {
            self.done.len()..self.paths.len()
        }
    }
}

/// A candidate simulated on all its particles, before it becomes a node:
/// the belief after it, and what the node's tests will ask of it.
#[derive(Clone, Debug)]
struct Finished {
    pending: Pending,
    belief: Belief,
    progress: [f64; 3],
    key: Vec<[i64; 2]>,
    /// [`PhisSearch::goal_cost`].
    goal: Option<f64>,
}

/// How many rounds a layer's screened candidates are simulated in, the
/// cheapest first. A goal found in one round lets the later rounds skip
/// the candidates it already beats ([`ReachFloor`]): on a robust search
/// that finds a one-push plan, most of the root's rollouts. More rounds
/// would make the simulator calls smaller for little more to skip.
const ROUNDS: usize = 4;

/// A node the goal test recorded, and how its plan rates.
#[derive(Clone, Copy, Debug)]
struct Found {
    node: usize,
    rating: Rating,
}

/// PHIS (Algorithm 5): breadth-first over every radius of R_{ν,h}, each layer
/// one simulator batch; the answer is the successful path with the least
/// execution time. Once it has one, a push whose arm path plus the least
/// path left to any goal (the straight line to the grasp point, and at
/// least the reach from outside the shelf) costs as much is not simulated.
///
/// Robust PHIS (`rphis`) searches the same tree over beliefs: every node
/// holds K particles ([`crate::planner::RobustParams::particles`]) drawn from
/// [`PlanSettings::uncertainty`], each candidate push is simulated on every
/// particle with its own actuation noise, and a node is a goal when the
/// share of particles with an empty Π(X) and a clear reach reaches
/// [`crate::planner::RobustParams::confidence`]. A candidate is first simulated on one
/// particle, and if it broke no rule there on the rest, in up to four
/// rounds, the cheapest first, so that a goal found in one
/// round spares the later rounds the pushes it beats. Beside the particles it pushes the scene's
/// own poses without noise, in the same batch, and a goal must work there
/// too. It returns the cheapest such plan, and otherwise the most likely
/// one (those that work without noise first, each push discounting its
/// share by 5%), with its probability. Under noise a plan of two pushes or
/// more is then shortcut (`src/planner/shortcut.rs`): replayed on fresh
/// particles with each push left out in turn, it loses the pushes it does
/// not need by that ranking.
///
/// The search is a state machine ([`Search`]), so a bench can put the
/// layers of many scenes into one simulator batch.
pub struct PhisSearch<'a> {
    scene: &'a Scene,
    settings: PlanSettings,
    set: PrimitiveSet,
    clock: Clock,
    model: Model,
    seeds: NoiseSeeds,
    nodes: Vec<Node>,
    layer: Vec<usize>,
    /// Candidates to simulate now.
    pending: Vec<Pending>,
    /// Candidates that passed the screen, to simulate on their other
    /// particles in the next rounds.
    screened: Vec<Pending>,
    /// How many screened candidates a round simulates.
    round: usize,
    /// Candidates simulated on every particle, which become the next
    /// layer's nodes once the layer's last round is in.
    finished: Vec<Finished>,
    /// The cost of a goal among the finished candidates that will be the
    /// best plan or be beaten by it (infinite until one is found).
    bound: f64,
    /// Whether a layer's rounds skip the candidates [`PhisSearch::bound`]
    /// beats (off only to test that skipping them changes no plan).
    skip_beaten: bool,
    /// Candidates made so far.
    made: u64,
    /// The cheapest node that meets the confidence.
    best: Option<Found>,
    /// The cheapest node that meets the confidence by the rule's Π(X) but
    /// not with the model's clearance: the answer when no node does.
    fallback: Option<Found>,
    /// The likeliest node short of the confidence (robust searches only).
    likely: Option<Found>,
    /// Whether the plan reports its probability (`rphis`).
    robust: bool,
    expanded: usize,
    budget_hit: bool,
    rejected: super::Rejections,
    /// When the search ran out of work; in lock-step runs it finishes later.
    done_at: Option<std::time::Duration>,
    /// The cheapest arm path length that reached each configuration (on a
    /// 0.1 mm grid): different pushes often leave the same state, and a
    /// state reached again at no less cost has nothing new below it.
    reached: std::collections::HashMap<Vec<[i64; 2]>, f64>,
    floor: ReachFloor,
    /// The answer's shortcutting, once the search is over (a robust search
    /// under noise with a plan of two pushes or more).
    shortcut: Option<Shortcut<'a>>,
    /// Whether a robust search shortcuts its answer (off only to test it).
    shorten: bool,
    /// Rollouts the search simulated: the shortcut takes no more.
    rollouts: usize,
    /// Plans not taken as goals ([`Search::pass_over`]): a node at the end
    /// of one is searched below like any other.
    past: Vec<Vec<Action>>,
}
