//! The bench engine: every scene × planner × noise level of a suite,
//! planned, judged and written as [`SolveReport`](crate::report::SolveReport)
//! lines to a results file that survives kills ([`run`], with resume and
//! shards), merged across shards ([`merge`]) and summarised as the paper's
//! table ([`summarise`]).
//!
//! ```no_run
//! use phpush::bench::{BenchSettings, Quiet, discover, run, summarise, table_markdown};
//! use phpush::backend::{BackendChoice, select};
//! use phpush::sim::PhysicsParams;
//!
//! let scenes = discover(&["scenes/papallas".into()])?;
//! let backend = select(BackendChoice::Cpu, PhysicsParams::default())?;
//! let settings = BenchSettings::default();
//! let done = run(&scenes, &backend, "results.jsonl".as_ref(), &settings, &Quiet)?;
//! print!("{}", table_markdown(&summarise(&done.lines, &settings.planners)));
//! # Ok::<(), phpush::Error>(())
//! ```

mod calibration;
#[cfg(feature = "render")]
mod charts;
mod discover;
mod keys;
mod merge;
#[cfg(feature = "render")]
mod page;
mod runner;
mod store;
mod summary;

pub use calibration::{Bin, Calibration, calibration, calibration_markdown};
#[cfg(feature = "render")]
pub use charts::write_report;
pub use discover::{SceneEntry, discover, folders};
pub use keys::{PairKey, Shard, condition, key};
pub use merge::{Merged, merge};
#[cfg(feature = "render")]
pub use page::{PageScene, report_page, scenes_of};
pub use runner::{
    BenchOutcome, BenchSettings, MAX_JOBS, Progress, Quiet, Stages, default_jobs, run,
};
pub use store::{ResultsLock, ValidLines, read_valid, regular_or_absent, rewrite};
pub use summary::{Row, TABLE_COLUMNS, summarise, table_cells, table_markdown};
