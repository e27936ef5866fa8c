//! Python bindings of phpush: `phpush.h0`, scenes, `inspect`, `solve`,
//! `bench` and `export`, over the Rust library. Planning and simulation run
//! with the GIL released; errors become `ValueError` (bad input) or
//! `OSError` (a file), with the library's own messages.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::DVec2;
use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use core::analysis::{Inspection, TopologyParams};
use core::backend::select;
use core::bench::{BenchSettings, Shard, discover, summarise, table_markdown};
use core::export::ShelfPose;
use core::plan_file::SavedPlan;
use core::planner::planner_by_name;
use core::report::{Context, RunOptions, SolveReport};
use phpush_core as core;

mod kwargs;
use kwargs::from_kwargs;

/// The library's error as the Python exception a user expects.
fn py_err(e: core::Error) -> PyErr {
    match e {
        core::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// `json.loads(text)`: reports and inspections reach Python as plain dicts.
fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| value_err(format!("could not encode JSON: {e}")))
}

/// An (n, 2) float64 array from anything numpy takes (a list of pairs too).
fn points_of(py: Python<'_>, points: &Bound<'_, PyAny>) -> PyResult<Vec<DVec2>> {
    let np = py.import("numpy")?;
    let arr = np.call_method1("ascontiguousarray", (points, "float64"))?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != 2 {
        return Err(value_err(format!(
            "points must be an (n, 2) array of x, y, got shape {shape:?}"
        )));
    }
    let arr: PyReadonlyArray2<f64> = arr.extract()?;
    let view = arr.as_array();
    let pts: Vec<DVec2> = view
        .rows()
        .into_iter()
        .map(|r| DVec2::new(r[0], r[1]))
        .collect();
    if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
        return Err(value_err(format!("point {i} is not finite: {:?}", pts[i])));
    }
    Ok(pts)
}

/// The H0 persistence diagram of 2D points, in ripser.py's layout: an
/// (k, 2) float64 array of [birth, death] rows, deaths ascending, the
/// essential class last with death `inf`; zero-length bars (duplicate
/// points) are dropped, as ripser drops them. Drops in for
/// `ripser(X, maxdim=0)["dgms"][0]`.
#[pyfunction]
fn h0<'py>(py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = points_of(py, points)?;
    let bars = py.detach(|| core::topology::h0_bars(&pts));
    let rows: Vec<Vec<f64>> = bars
        .iter()
        .filter(|b| b.death > b.birth)
        .map(|b| vec![b.birth, b.death])
        .collect();
    if rows.is_empty() {
        return Ok(PyArray2::zeros(py, [0, 2], false));
    }
    PyArray2::from_vec2(py, &rows).map_err(|e| value_err(e.to_string()))
}

/// A scene: a shelf, its cylinders, the target and the arm
/// (`docs/scene-format.md`).
#[pyclass(frozen, module = "phpush")]
#[derive(Clone)]
struct Scene {
    inner: core::scene::Scene,
    /// Where it came from: its file, or `<dict>`.
    #[pyo3(get)]
    source: String,
}

#[pymethods]
impl Scene {
    /// A scene from a dict in the scene format, validated as a file is.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = py.import("json")?.call_method1("dumps", (d,))?.extract()?;
        let inner =
            core::scene::parse_scene(text.as_bytes(), Path::new("<dict>")).map_err(py_err)?;
        Ok(Scene {
            inner,
            source: "<dict>".into(),
        })
    }

    /// The scene as a dict in the scene format.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_loads(py, &to_json(&self.inner)?)
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Obstacle centres, an (n, 2) array (shelf frame, m).
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_array(py, &self.inner.obstacles)
    }

    /// The target's centre (m).
    #[getter]
    fn target(&self) -> (f64, f64) {
        (self.inner.target[0], self.inner.target[1])
    }

    /// Shelf depth and width (m).
    #[getter]
    fn shelf(&self) -> (f64, f64) {
        (self.inner.shelf.depth, self.inner.shelf.width)
    }

    /// Cylinder radius (m).
    #[getter]
    fn object_radius(&self) -> f64 {
        self.inner.object_radius
    }

    /// The arm: radius, gripper width, speed (m/s), push height and force
    /// limit, defaults filled in.
    #[getter]
    fn arm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_loads(py, &to_json(&self.inner.arm)?)
    }

    /// 16 hex digits over the scene's content, as results record it.
    #[getter]
    fn content_hash(&self) -> String {
        self.inner.content_hash()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {} obstacles, from {})",
            self.inner.name,
            self.inner.obstacles.len(),
            self.source
        )
    }
}

fn points_array<'py>(py: Python<'py>, pts: &[[f64; 2]]) -> Bound<'py, PyArray2<f64>> {
    let arr = PyArray2::zeros(py, [pts.len(), 2], false);
    // The array was just made here, so nothing else can be viewing it.
    let mut view = unsafe { arr.as_array_mut() };
    for (i, p) in pts.iter().enumerate() {
        view[[i, 0]] = p[0];
        view[[i, 1]] = p[1];
    }
    arr
}

/// Reads and validates a scene file.
#[pyfunction]
fn load_scene(path: PathBuf) -> PyResult<Scene> {
    let inner = core::scene::load_scene(&path).map_err(py_err)?;
    Ok(Scene {
        inner,
        source: path.display().to_string(),
    })
}

/// Π(X), the H0 diagram, R_ν, R_{ν,h} and every candidate paper push of
/// the scene's start, as a dict (what `phpush inspect --json` prints).
#[pyfunction]
#[pyo3(signature = (scene, nu = TopologyParams::default().nu))]
fn inspect<'py>(py: Python<'py>, scene: &Scene, nu: f64) -> PyResult<Bound<'py, PyAny>> {
    if !(nu.is_finite() && (0.0..=1.0).contains(&nu)) {
        return Err(value_err(format!(
            "nu must be a length in metres between 0 and 1, got {nu}"
        )));
    }
    let params = TopologyParams { nu };
    let inspection = py.detach(|| Inspection::new(&scene.source, &scene.inner, &params));
    json_loads(py, &to_json(&inspection)?)
}

/// One push of a report.
#[pyclass(frozen, get_all, module = "phpush")]
struct Action {
    /// `sweep`, `reverse-sweep`, `deep-sweep`, `room-sweep`, `short-sweep`,
    /// `straight` or `pick`.
    primitive: String,
    /// The persistent radius r of the cluster pushed (m), or None.
    radius: Option<f64>,
    /// Obstacle indices the push aims at.
    objects: Vec<usize>,
    /// `up` or `down` in Π(X)'s frame, or None.
    direction: Option<String>,
    /// Unit direction of the arm link into the shelf.
    heading: (f64, f64),
    /// Tip waypoints (shelf frame, m).
    waypoints: Vec<(f64, f64)>,
    /// Obstacle centres after the push on the evaluator (None: not executed).
    obstacles_after: Option<Vec<(f64, f64)>>,
    /// The target after the push (None: not executed).
    target_after: Option<(f64, f64)>,
    /// Obstacles picked off the shelf by then (None: not executed).
    removed_after: Option<Vec<usize>>,
    /// The push jammed a cylinder.
    jammed: bool,
    /// The 3D arm passed its force limit and retracted.
    stalled: bool,
    /// The rule this push broke, or None.
    failure: Option<String>,
}

#[pymethods]
impl Action {
    fn __repr__(&self) -> String {
        format!(
            "Action({} of {:?}, {} waypoints)",
            self.primitive,
            self.objects,
            self.waypoints.len()
        )
    }
}

fn pairs(v: &[[f64; 2]]) -> Vec<(f64, f64)> {
    v.iter().map(|p| (p[0], p[1])).collect()
}

impl Action {
    fn new(a: &core::report::ActionReport) -> Self {
        Action {
            primitive: core::report::variant_name(&a.primitive),
            radius: a.radius,
            objects: a.objects.clone(),
            direction: a.direction.as_ref().map(core::report::variant_name),
            heading: (a.heading[0], a.heading[1]),
            waypoints: pairs(&a.waypoints),
            obstacles_after: a.state_after.as_ref().map(|s| pairs(&s.obstacles)),
            target_after: a.state_after.as_ref().map(|s| (s.target[0], s.target[1])),
            removed_after: a.state_after.as_ref().map(|s| s.removed.clone()),
            jammed: a.jammed,
            stalled: a.stalled,
            failure: a.failure.clone(),
        }
    }
}

/// A solve, judged: the typed `phpush solve --json` document
/// (`docs/results.md`). `to_dict()` gives every field.
#[pyclass(frozen, module = "phpush")]
struct Report {
    inner: SolveReport,
    /// The scene it was planned on, for its page.
    scene: Option<core::scene::Scene>,
}

#[pymethods]
impl Report {
    /// The planner.
    #[getter]
    fn planner(&self) -> String {
        self.inner.planner.clone()
    }
    /// The scene, as given.
    #[getter]
    fn scene(&self) -> String {
        self.inner.scene.clone()
    }
    /// How planning ended: `solved`, `budget` or `infeasible`.
    #[getter]
    fn status(&self) -> String {
        core::report::variant_name(&self.inner.status)
    }
    /// The nominal execution met every rule on the evaluator.
    #[getter]
    fn success(&self) -> bool {
        self.inner.success
    }
    /// The first rule it broke, or None.
    #[getter]
    fn failure(&self) -> Option<String> {
        self.inner.failure.clone()
    }
    /// The pushes, in order.
    #[getter]
    fn actions(&self) -> Vec<Action> {
        self.inner.actions.iter().map(Action::new).collect()
    }
    /// Wall-clock planning time (s).
    #[getter]
    fn planning_time_s(&self) -> f64 {
        self.inner.planning_time_s
    }
    /// Simulated arm time of the episode (s), not wall time.
    #[getter]
    fn execution_time_s(&self) -> f64 {
        self.inner.execution_time_s
    }
    /// Search nodes expanded.
    #[getter]
    fn nodes_expanded(&self) -> usize {
        self.inner.nodes_expanded
    }
    /// `3d` or `2d`: which physics judged `success`.
    #[getter]
    fn evaluator(&self) -> String {
        self.inner.evaluator.clone()
    }
    /// Success under noise over the trials, or None without trials.
    #[getter]
    fn success_rate(&self) -> Option<f64> {
        self.inner.success_rate()
    }
    /// Every field, as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_loads(py, &self.inner.to_json())
    }
    /// The document as JSON, as `phpush solve --json` prints it (one line).
    fn to_json(&self) -> String {
        self.inner.to_json()
    }
    /// This result as a self-contained HTML page (the page `bench --report`
    /// writes, for one result): its verdicts and its plan, animated step
    /// by step. Written to `path` too when given; returns the page.
    #[pyo3(signature = (path = None))]
    fn to_html(&self, path: Option<PathBuf>) -> PyResult<String> {
        let one = std::slice::from_ref(&self.inner);
        let scenes = match &self.scene {
            Some(s) => HashMap::from([(self.inner.scene.clone(), (s.clone(), None))]),
            None => core::bench::scenes_of(one),
        };
        let name = scenes
            .get(&self.inner.scene)
            .map_or(self.inner.scene.as_str(), |(s, _)| s.name.as_str());
        let title = format!("phpush: {name} by {}", self.inner.planner);
        let html = core::bench::report_page(&title, one, &[], &[], &scenes);
        if let Some(p) = path {
            core::output::write_file(&p, html.as_bytes()).map_err(py_err)?;
        }
        Ok(html)
    }
    fn __repr__(&self) -> String {
        format!(
            "Report({} on {}: {}, {} pushes)",
            self.inner.planner,
            self.inner.scene,
            if self.inner.success {
                "success"
            } else {
                "failure"
            },
            self.inner.actions.len()
        )
    }
}

/// The planner names, in the table's order: every name `solve` and
/// `bench` take, as the CLI's `--planner` does.
#[pyfunction]
fn planners() -> Vec<&'static str> {
    core::planner::planner_names().collect()
}

/// Plans `scene` with `planner` and judges the plan, as `phpush solve`
/// does: nominally on the evaluator (3D by default) and on the other, then
/// in `trials` noisy worlds when there is noise. The keyword options are
/// the CLI's flags with underscores (`time_limit=` for `--time-limit`,
/// `phpush solve --help`), the library's `RunOptions`; one left out or
/// None keeps its default. An unknown keyword or a bad value raises
/// ValueError with the message the CLI prints.
#[pyfunction]
#[pyo3(signature = (scene, planner = "phis+", record = None, **options))]
fn solve(
    py: Python<'_>,
    scene: &Scene,
    planner: &str,
    record: Option<PathBuf>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Report> {
    let opts: RunOptions = from_kwargs(options)?;
    let run = opts.run_settings().map_err(py_err)?;
    let name = planner;
    let planner = planner_by_name(planner).map_err(py_err)?;
    if let Some(f) = &record {
        core::record::check_target(f, false).map_err(py_err)?;
    }
    let inner = py.detach(|| {
        let backend = select(opts.backend, run.physics)?;
        let mut s = scene.inner.clone();
        opts.apply_to(&mut s);
        let recording = core::record::Recording::new(&s, name, record.clone());
        let ctx = Context {
            sim: backend.sim.as_ref(),
            info: &backend.info,
            run: &run,
            record: recording.recorder(),
        };
        let r = core::report::solve(&s, &scene.source, planner.as_ref(), &ctx);
        if let Some((_, Some(e))) = recording.outcome() {
            core::log::note("solve", format!("recording failed: {e}"));
        }
        r.map(|r| (r, s.clone()))
    });
    let (inner, s) = inner.map_err(py_err)?;
    Ok(Report {
        inner,
        scene: Some(s),
    })
}

/// Runs every scene × planner, as `phpush bench` does: one JSON line per
/// pair appended to `out` at once (so a kill loses nothing finished), and
/// `resume=True` runs only the missing pairs (`skip_bad_lines=True` sets
/// aside lines of `out` that are not results instead of refusing the
/// file). The other keyword options are `solve`'s. Returns a dict: `reports`
/// (a Report per pair, in the run's order), `table` (a dict per row of the
/// paper's table) and `markdown` (the table as text).
#[pyfunction]
#[pyo3(signature = (scenes, out = "results.jsonl".into(), planners = None, jobs = None,
    resume = false, shard = None, skip_bad_lines = false, **options))]
#[pyo3(name = "bench")]
// Python's own arguments and the GIL token; the run's options are keywords.
#[allow(clippy::too_many_arguments)]
fn run_bench<'py>(
    py: Python<'py>,
    scenes: &Bound<'py, PyAny>,
    out: PathBuf,
    planners: Option<Vec<String>>,
    jobs: Option<usize>,
    resume: bool,
    shard: Option<String>,
    skip_bad_lines: bool,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let paths: Vec<PathBuf> = match scenes.extract::<PathBuf>() {
        Ok(p) => vec![p],
        Err(_) => scenes.extract()?,
    };
    let opts: RunOptions = from_kwargs(options)?;
    let defaults = BenchSettings::default();
    let settings = BenchSettings {
        levels: vec![opts.run_settings().map_err(py_err)?],
        resume,
        skip_bad_lines,
        planners: planners.unwrap_or(defaults.planners),
        jobs: jobs.unwrap_or(defaults.jobs),
        shard: shard
            .map(|s| s.parse::<Shard>())
            .transpose()
            .map_err(value_err)?,
        ..BenchSettings::default()
    };
    settings.validate().map_err(py_err)?;
    let done = py.detach(|| {
        let mut entries = discover(&paths)?;
        for e in &mut entries {
            opts.apply_to(&mut e.scene);
        }
        let backend = select(opts.backend, opts.physics()?)?;
        core::bench::run(&entries, &backend, &out, &settings, &core::bench::Quiet)
            .map(|done| (done, entries))
    });
    let (done, entries) = done.map_err(py_err)?;
    let scenes: HashMap<String, core::scene::Scene> = entries
        .into_iter()
        .map(|e| (e.path.display().to_string(), e.scene))
        .collect();
    let table = summarise(&done.lines, &settings.planners);
    let d = PyDict::new(py);
    let reports: Vec<Report> = done
        .lines
        .into_iter()
        .map(|inner| Report {
            scene: scenes.get(&inner.scene).cloned(),
            inner,
        })
        .collect();
    d.set_item(
        "reports",
        PyList::new(
            py,
            reports
                .into_iter()
                .map(|r| Py::new(py, r))
                .collect::<PyResult<Vec<_>>>()?,
        )?,
    )?;
    d.set_item("table", json_loads(py, &to_json(&table)?)?)?;
    d.set_item("markdown", table_markdown(&table))?;
    Ok(d)
}

/// The whole episode of an executed plan as a timed tool-tip trajectory in
/// the robot's base frame (`docs/export.md`): an (n, 6) array of rows
/// t (s), x, y, z (m), yaw (rad), waypoint (1.0 at a plan waypoint).
/// `shelf_pose` is (x, y, z, yaw) of the shelf frame in the base frame. A
/// plan that failed is refused unless `allow_failed`.
#[pyfunction]
#[pyo3(signature = (report, scene, shelf_pose, rate = 100.0, allow_failed = false))]
fn export<'py>(
    py: Python<'py>,
    report: &Report,
    scene: &Scene,
    shelf_pose: (f64, f64, f64, f64),
    rate: f64,
    allow_failed: bool,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (x, y, z, yaw) = shelf_pose;
    if ![x, y, z, yaw].iter().all(|v| v.is_finite()) {
        return Err(value_err("shelf_pose must be four finite numbers"));
    }
    core::export::check_rate(rate).map_err(py_err)?;
    let plan = SavedPlan::from_json(&report.inner.to_json()).map_err(value_err)?;
    if plan
        .scene_hash
        .as_deref()
        .is_some_and(|h| h != scene.inner.content_hash())
    {
        return Err(value_err(
            "the report is a plan for another scene (its scene_hash differs)",
        ));
    }
    let traj = plan
        .trajectory(&scene.inner, ShelfPose { x, y, z, yaw }, rate, allow_failed)
        .map_err(value_err)?;
    let rows: Vec<Vec<f64>> = traj
        .samples
        .iter()
        .map(|s| vec![s.t, s.x, s.y, s.z, s.yaw, f64::from(u8::from(s.waypoint))])
        .collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| value_err(e.to_string()))
}

/// The Rust module behind `import phpush`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(h0, m)?)?;
    m.add_function(wrap_pyfunction!(load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(run_bench, m)?)?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    m.add_class::<Scene>()?;
    m.add_class::<Report>()?;
    m.add_class::<Action>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
