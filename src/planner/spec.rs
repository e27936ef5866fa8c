//! What a row of the planner table ([`PLANNERS`], in `planner/mod.rs`
//! beside the planners' modules) holds, and the lookups every front end
//! goes through.

use super::{Action, PLANNERS, Plan, PlanSettings, Planner, Search, drive_search};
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
    /// Whether `--verify auto` (the default) checks its plans in 3D before
    /// they are returned ([`super::verify::Verify::Auto`]).
    pub checked: bool,
    /// How it is built.
    pub build: Build,
}

/// A row of [`PLANNERS`], not checked in 3D by default.
pub(crate) const fn spec(name: &'static str, default: bool, build: Build) -> PlannerSpec {
    PlannerSpec {
        name,
        default,
        checked: false,
        build,
    }
}

impl PlannerSpec {
    /// This row, its plans checked in 3D by default.
    pub(crate) const fn check_in_3d(self) -> Self {
        PlannerSpec {
            checked: true,
            ..self
        }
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

    fn plan_past(
        &self,
        scene: &Scene,
        sim: &dyn Simulator,
        settings: &PlanSettings,
        past: &[Vec<Action>],
    ) -> Option<Result<Plan>> {
        let mut search = (self.search)(scene, *settings, sim.info().kind);
        search.pass_over(past).then(|| drive_search(search, sim))
    }
}
