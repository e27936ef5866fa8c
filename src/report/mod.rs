//! Typed results: a plan judged on the evaluators ([`judge`], [`solve`])
//! gives a [`SolveReport`], the document `phpush solve --json` prints and
//! each line of a bench results file holds (`docs/results.md`).

mod judge;
mod options;
pub(crate) mod record;

pub use judge::{Context, RunSettings, checked, judge, solve};
pub use options::{PrimitiveKind, RunOptions};
pub use record::{
    ActionReport, NoiseLevel, RunFields, RunRecord, SolveReport, StateReport, TrialReport, Verdict,
    Verdicts, variant_name,
};
