//! Why a planner set a simulated push aside, counted for diagnosing failures.

use super::Transition;
use crate::rules::Failure;
use crate::scene::Config;

/// Why a planner rejected a simulated push. `Display` gives the sentence
/// results record under `rejected_pushes`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Rejection {
    /// The push broke a rule.
    Broke(Failure),
    /// Nothing moved: a failure in the paper's sense.
    NothingMoved,
    /// Too few of a robust search's particles stayed alive.
    TooLikelyToFail,
    /// It left no fewer blockers than its parent (`rphis`' screen).
    NoFewerBlockers,
    /// GRTC's push left its blocker in Π(X).
    BlockerStayed,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Rejection::Broke(why) => why.as_str(),
            Rejection::NothingMoved => "nothing moved",
            Rejection::TooLikelyToFail => "too likely to fail",
            Rejection::NoFewerBlockers => "no fewer blockers",
            Rejection::BlockerStayed => "the blocker stayed in the path region",
        })
    }
}

/// Counts of rejected pushes by reason.
pub type Rejections = std::collections::BTreeMap<Rejection, usize>;

/// Records why a transition was rejected; returns the new configuration if any.
pub(crate) fn note(rejected: &mut Rejections, t: Transition) -> Option<Config> {
    let why = match t {
        Transition::Moved(c) => return Some(c),
        Transition::Unchanged => Rejection::NothingMoved,
        Transition::Failed(why) => Rejection::Broke(why),
    };
    *rejected.entry(why).or_default() += 1;
    None
}
