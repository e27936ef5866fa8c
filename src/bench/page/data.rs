//! What the page's script draws from: the table's cells, each scene's shelf
//! and start, and each result line's verdicts and states, as one JSON
//! document. Geometry is computed here (Π(X) of every state included), so
//! the script only draws.

use std::collections::{BTreeMap, HashMap};

use glam::DVec2;
use serde::Serialize;

use crate::bench::summary::{Row, TABLE_COLUMNS, table_cells};
use crate::region::path_region;
use crate::render::{PALETTE, REGION_RGB, TARGET_RGB};
use crate::report::{ActionReport, SolveReport, StateReport, variant_name};
use crate::scene::{Config, Scene};

/// The whole document.
#[derive(Serialize)]
pub(super) struct PageData {
    title: String,
    colours: Colours,
    columns: &'static [&'static str],
    rows: Vec<TableRow>,
    scenes: Vec<SceneData>,
    pairs: Vec<PairData>,
}

#[derive(Serialize)]
struct Colours {
    palette: Vec<String>,
    target: String,
    region: String,
}

#[derive(Serialize)]
struct TableRow {
    folder: String,
    planner: String,
    /// Per column, the text and the number it sorts by (none: text).
    cells: Vec<(String, Option<f64>)>,
}

#[derive(Serialize)]
struct SceneData {
    name: String,
    path: String,
    depth: f64,
    width: f64,
    r: f64,
    /// The arm's half-width (m), the tip's radius in the pictures.
    arm_r: f64,
    start: StateData,
    /// Why the picture may not be the scene that was run.
    note: Option<String>,
}

#[derive(Serialize)]
struct StateData {
    o: Vec<[f64; 2]>,
    t: [f64; 2],
    #[serde(skip_serializing_if = "Vec::is_empty")]
    removed: Vec<usize>,
    /// Π(X) of this state, four corners.
    region: [[f64; 2]; 4],
}

#[derive(Serialize)]
struct Verdict {
    ok: bool,
    why: Option<String>,
}

#[derive(Serialize)]
struct PairData {
    /// Index into `scenes`; none when the scene could not be read.
    scene: Option<usize>,
    name: String,
    planner: String,
    folder: String,
    condition: String,
    status: String,
    success: bool,
    failure: Option<String>,
    evaluator: String,
    d2: Verdict,
    d3: Verdict,
    /// Successes and trials, where trials ran.
    trials: Option<(usize, usize)>,
    trial_failures: BTreeMap<String, usize>,
    plan_s: f64,
    exec_s: f64,
    actions: Vec<ActionData>,
}

#[derive(Serialize)]
struct ActionData {
    primitive: String,
    objects: Vec<usize>,
    wp: Vec<[f64; 2]>,
    /// `"jammed"`, `"stalled"` or `"missed grasp"`.
    mark: Option<&'static str>,
    pick: Option<usize>,
    failure: Option<String>,
    state: Option<StateData>,
}

/// Millimetre-and-a-tenth precision keeps the page small and loses nothing
/// a picture shows.
fn q(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

fn qp(p: DVec2) -> [f64; 2] {
    [q(p.x), q(p.y)]
}

fn hex(c: (u8, u8, u8)) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

fn state(scene: &Scene, c: &Config) -> StateData {
    let region = path_region(scene, c).polygon().map(qp);
    StateData {
        o: c.obstacles.iter().copied().map(qp).collect(),
        t: qp(c.target),
        removed: c.removed.clone(),
        region,
    }
}

fn scene_data(path: &str, scene: &Scene, note: Option<String>) -> SceneData {
    SceneData {
        name: scene.name.clone(),
        path: path.to_string(),
        depth: scene.shelf.depth,
        width: scene.shelf.width,
        r: scene.object_radius,
        arm_r: scene.arm.radius,
        start: state(scene, &scene.config()),
        note,
    }
}

fn action(scene: Option<&Scene>, a: &ActionReport) -> ActionData {
    let mark = if a.jammed {
        Some("jammed")
    } else if a.stalled {
        Some("stalled")
    } else if a.missed_grasp {
        Some("missed grasp")
    } else {
        None
    };
    ActionData {
        primitive: variant_name(&a.primitive),
        objects: a.objects.clone(),
        wp: a.waypoints.iter().map(|p| [q(p[0]), q(p[1])]).collect(),
        mark,
        pick: a.grasp.map(|g| g.object),
        failure: a.failure.clone(),
        state: scene
            .zip(a.state_after.as_ref())
            .map(|(s, st)| state(s, &StateReport::config(st))),
    }
}

fn verdict(v: &crate::report::Verdict) -> Verdict {
    Verdict {
        ok: v.success,
        why: v.failure.clone(),
    }
}

/// A scene as the page knows it: the scene, and a note where it may not be
/// the one the line was run on.
pub type PageScene = (Scene, Option<String>);

impl PageData {
    /// The document for `lines`, summarised as `rows`; `scenes` maps a line's
    /// `scene` to its scene (a line whose scene is missing gets a card
    /// without a picture).
    pub(super) fn new(
        title: &str,
        lines: &[SolveReport],
        rows: &[Row],
        scenes: &HashMap<String, PageScene>,
    ) -> Self {
        let mut index: HashMap<&str, usize> = HashMap::new();
        let mut scene_list = Vec::new();
        let pairs = lines
            .iter()
            .map(|l| {
                let found = scenes.get(&l.scene);
                let at = found.map(|(s, note)| {
                    *index.entry(l.scene.as_str()).or_insert_with(|| {
                        scene_list.push(scene_data(&l.scene, s, note.clone()));
                        scene_list.len() - 1
                    })
                });
                let scene = found.map(|(s, _)| s);
                PairData {
                    scene: at,
                    name: scene.map_or_else(|| l.scene.clone(), |s| s.name.clone()),
                    planner: l.planner.clone(),
                    folder: l.folder.clone().unwrap_or_default(),
                    condition: crate::bench::condition(l.noise, l.closed_loop),
                    status: variant_name(&l.status),
                    success: l.success,
                    failure: l.failure.clone(),
                    evaluator: l.evaluator.clone(),
                    d2: verdict(&l.verdicts.two_d),
                    d3: verdict(&l.verdicts.three_d),
                    trials: l.trials.as_ref().map(|t| (t.successes, t.trials)),
                    trial_failures: l
                        .trials
                        .as_ref()
                        .map(|t| t.trial_failures.clone())
                        .unwrap_or_default(),
                    plan_s: l.planning_time_s,
                    exec_s: q(l.execution_time_s),
                    actions: l.actions.iter().map(|a| action(scene, a)).collect(),
                }
            })
            .collect();
        PageData {
            title: title.to_string(),
            colours: Colours {
                palette: PALETTE.iter().copied().map(hex).collect(),
                target: hex(TARGET_RGB),
                region: hex(REGION_RGB),
            },
            columns: &TABLE_COLUMNS,
            rows: rows
                .iter()
                .map(|r| TableRow {
                    folder: r.folder.clone(),
                    planner: r.planner.clone(),
                    cells: table_cells(r).into_iter().collect(),
                })
                .collect(),
            scenes: scene_list,
            pairs,
        }
    }
}
