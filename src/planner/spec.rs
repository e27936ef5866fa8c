//! The table of planners: every name the CLI, the library and Python
//! accept, and how each is built. Adding a planner is one row here and its
//! own file.

use super::{
    Greedy, GreedyRule, Grtc, Plan, PlanSettings, Planner, PrimitiveSet, Rphia, Search,
    drive_search,
};
use super::{PhimSearch, PhisSearch};
use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::sim::{BackendKind, Simulator};

/// Builds a planner's search on a scene; the backend sizes its batches.
pub type SearchFn = for<'a> fn(&'a Scene, PlanSettings, BackendKind) -> Box<dyn Search + 'a>;

/// How a planner is built.
#[derive(Clone, Copy)]
pub enum Build {
    /// A planner that runs its own loop on the simulator.
    Planner(fn() -> Box<dyn Planner>),
    /// A [`Search`]: run alone by [`drive_search`], or in lock-step with
    /// others on the GPU ([`super::lockstep`]).
    Search(SearchFn),
}

/// One row of the table.
#[derive(Clone, Copy)]
pub struct PlannerSpec {
    /// The name on the command line and in results.
    pub name: &'static str,
    /// Whether `bench` runs it unless told otherwise.
    pub default: bool,
    /// How it is built.
    pub build: Build,
}

/// Every planner, in table order. The robust ones and PHIM plan many
/// particles at a time and are asked for by name.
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
    ),
    spec(
        "phis+",
        true,
        Build::Search(|s, p, _| Box::new(PhisSearch::new(s, p, PrimitiveSet::Plus))),
    ),
    spec("rphia", false, Build::Planner(|| Box::new(Rphia))),
    spec(
        "rphis",
        false,
        Build::Search(|s, p, _| Box::new(PhisSearch::robust(s, p))),
    ),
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
    spec("grtc", true, Build::Planner(|| Box::new(Grtc::default()))),
    spec(
        "random",
        true,
        Build::Planner(|| Box::new(Greedy::new(GreedyRule::Random, PrimitiveSet::Paper))),
    ),
];

const fn spec(name: &'static str, default: bool, build: Build) -> PlannerSpec {
    PlannerSpec {
        name,
        default,
        build,
    }
}

/// Every planner name, in table order.
pub fn planner_names() -> impl Iterator<Item = &'static str> {
    PLANNERS.iter().map(|p| p.name)
}

/// The planners `bench` runs unless told, in table order.
pub fn default_planners() -> impl Iterator<Item = &'static str> {
    PLANNERS.iter().filter(|p| p.default).map(|p| p.name)
}

/// The row of the planner called `name`.
pub fn planner_spec(name: &str) -> Result<&'static PlannerSpec> {
    PLANNERS.iter().find(|p| p.name == name).ok_or_else(|| {
        Error::Input(format!(
            "unknown planner '{name}' (known: {})",
            planner_names().collect::<Vec<_>>().join(", ")
        ))
    })
}

/// The planner called `name`.
pub fn planner_by_name(name: &str) -> Result<Box<dyn Planner>> {
    let spec = planner_spec(name)?;
    Ok(match spec.build {
        Build::Planner(make) => make(),
        Build::Search(search) => Box::new(Searching {
            name: spec.name,
            search,
        }),
    })
}

/// The search of the planner called `name` on `scene`, for a lock-step
/// run; `None` for a planner that is not a search.
pub fn lockstep_search<'a>(
    name: &str,
    scene: &'a Scene,
    settings: PlanSettings,
    backend: BackendKind,
) -> Option<Box<dyn Search + 'a>> {
    match planner_spec(name).ok()?.build {
        Build::Search(search) => Some(search(scene, settings, backend)),
        Build::Planner(_) => None,
    }
}

/// `name` is a search, so it can run in lock-step ([`lockstep_search`]).
pub fn is_lockstep(name: &str) -> bool {
    planner_spec(name).is_ok_and(|p| matches!(p.build, Build::Search(_)))
}

/// A search run alone as a planner.
struct Searching {
    name: &'static str,
    search: SearchFn,
}

impl Planner for Searching {
    fn name(&self) -> &'static str {
        self.name
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Result<Plan> {
        drive_search((self.search)(scene, *settings, sim.info().kind), sim)
    }
}
