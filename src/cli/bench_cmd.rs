use std::collections::{BTreeMap, HashSet};
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::Value;

use super::results_file::{ResultsLock, rewrite};
use super::solve_cmd::{Context, PlanOpts, provenance, report};
use phpush::backend::{Backend, select};
use phpush::error::Error;
use phpush::planner::{
    DEFAULT_PLANNERS, LockstepStats, Plan, PlanSettings, is_phis, phis_lockstep, phis_search,
    planner_by_name,
};
use phpush::render::{BarChart, LineChart, bar_chart, line_chart};
use phpush::scene::{Scene, load_scene, scene_files};
use phpush::sim::PhysicsParams;

/// Runs every scene × planner, appending one JSONL line per finished pair,
/// and prints the paper's table per scene folder and planner.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene files or directories (searched recursively).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Comma-separated planners (the robust rphia and rphis too when named).
    #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_PLANNERS.iter().map(|s| s.to_string()))]
    planners: Vec<String>,
    /// JSONL results file; each finished pair is appended and flushed at once
    /// (one line per pair, every field: docs/results.md).
    #[arg(long, default_value = "results.jsonl")]
    out: PathBuf,
    /// Keep the valid lines already in --out and run only the missing pairs;
    /// a half-written last line is dropped and redone.
    #[arg(long)]
    resume: bool,
    /// Pairs run in parallel (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only shard K of N (1-based): every N-th scene × planner pair in the
    /// fixed order scenes (sorted paths) × planners, starting at the K-th.
    /// Combine the shards' JSONL files with `phpush merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    #[command(flatten)]
    opts: PlanOpts,
    /// Robustness curve: run everything at each of these noise levels
    /// (σ_p = σ_a, m; comma-separated, e.g. 0,0.0025,0.005,0.01,0.02), with
    /// --trials trials each; --report then adds a chart of success against σ.
    #[arg(long, value_delimiter = ',', value_name = "SIGMAS")]
    noise: Option<Vec<f64>>,
    /// Also write DIR/report.md (the table) and one SVG bar chart each for
    /// success rate, mean actions, planning time and execution time.
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// PHIS searches planned together on the GPU: each layer of a wave is one
    /// batch across its searches, and a wave's results are written before
    /// the next starts (so a kill loses at most one wave, and each search's
    /// time limit starts with its wave).
    #[arg(long, default_value_t = 1024, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    wave: u64,
    /// Print the table as JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// Most threads `--jobs` may ask for: far beyond any machine's cores, and
/// low enough that spawning them cannot exhaust the process's threads.
const MAX_JOBS: usize = 1024;

/// `--jobs`: at least 1 and at most [`MAX_JOBS`]; unset, every core.
fn check_jobs(jobs: Option<usize>) -> phpush::Result<usize> {
    match jobs {
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
        Some(n) if (1..=MAX_JOBS).contains(&n) => Ok(n),
        Some(n) => Err(Error::Input(format!(
            "--jobs must be between 1 and {MAX_JOBS}, got {n}"
        ))),
    }
}

/// One noise level of a run: its flags and the planner settings from them.
struct Level {
    opts: PlanOpts,
    settings: PlanSettings,
}

/// The levels a run covers: the flags as given, or one per `--noise` value.
fn levels(a: &Args) -> phpush::Result<Vec<Level>> {
    let opts = match &a.noise {
        None => vec![a.opts.clone()],
        Some(sigmas) => {
            if a.opts.pose_noise != 0.0 || a.opts.actuation_noise != 0.0 {
                return Err(Error::Input(
                    "--noise sets both noises; leave out --pose-noise and --actuation-noise".into(),
                ));
            }
            let mut seen = Vec::new();
            for &s in sigmas {
                if seen.contains(&s) {
                    return Err(Error::Input(format!("--noise lists {s} twice")));
                }
                seen.push(s);
            }
            seen.into_iter()
                .map(|s| PlanOpts {
                    pose_noise: s,
                    actuation_noise: s,
                    ..a.opts.clone()
                })
                .collect()
        }
    };
    opts.into_iter()
        .map(|o| {
            Ok(Level {
                settings: o.settings()?,
                opts: o,
            })
        })
        .collect()
}

/// The condition string of a level, as [`condition`] reads it from a line.
fn level_condition(o: &PlanOpts) -> String {
    condition(&serde_json::json!({
        "noise": {"pose": o.pose_noise, "actuation": o.actuation_noise},
        "closed_loop": o.closed_loop,
    }))
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let started = Instant::now();
    let levels = levels(&a)?;
    for (k, p) in a.planners.iter().enumerate() {
        planner_by_name(p)?;
        if a.planners[..k].contains(p) {
            return Err(Error::Input(format!(
                "--planners names {p} twice; every pair would be counted twice"
            )));
        }
    }
    let jobs = check_jobs(a.jobs)?;
    if let Some(dir) = &a.report {
        // Made now, so a report path that cannot be written fails before the run.
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let files = scene_files(&a.scenes)?;
    if files.is_empty() {
        let names: Vec<String> = a.scenes.iter().map(|p| p.display().to_string()).collect();
        return Err(Error::Input(format!(
            "no scene files (*.json) in {}",
            names.join(", ")
        )));
    }
    let scenes = files
        .iter()
        .map(|f| load_scene(f).map(|s| (f.clone(), s)))
        .collect::<phpush::Result<Vec<_>>>()?;
    let backend = select(a.opts.backend, PhysicsParams::default())?;
    let mut stages = Stages {
        backend: started.elapsed(),
        ..Stages::default()
    };
    say!(
        "bench",
        "backend: {} ({}); {}",
        backend.info.name,
        backend.info.adapter,
        backend.info.reason
    );
    let _lock = ResultsLock::take(&a.out)?;
    if !a.resume {
        keep_old_results(&a.out)?;
    }
    let mut lines = if a.resume {
        let expected = provenance(&levels[0].opts, &levels[0].settings, &backend.info.name);
        resumable(&a.out, &scenes, &expected["fingerprint"])?
    } else {
        Vec::new()
    };
    rewrite(&a.out, &lines)?;
    let done: HashSet<PairKey> = lines.iter().filter_map(key).collect();
    let conditions: Vec<String> = levels.iter().map(|l| level_condition(&l.opts)).collect();
    let planners = &a.planners;
    let todo: Vec<(usize, usize, &String)> = (0..levels.len())
        .flat_map(|l| (0..scenes.len()).flat_map(move |i| planners.iter().map(move |p| (l, i, p))))
        .enumerate()
        .filter(|(k, _)| a.shard.is_none_or(|s| s.owns(*k)))
        .map(|(_, pair)| pair)
        .filter(|(l, i, p)| {
            let k = (
                files[*i].display().to_string(),
                p.to_string(),
                conditions[*l].clone(),
            );
            !done.contains(&k)
        })
        .collect();
    say!(
        "bench",
        "{} pairs to run, {} already in {}",
        todo.len(),
        done.len(),
        a.out.display()
    );
    let bar = progress_bar(todo.len());
    let file = OpenOptions::new()
        .append(true)
        .open(&a.out)
        .map_err(|e| Error::io(&a.out, e))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::Input(format!("cannot start {jobs} threads: {e}")))?;
    let runner = Runner {
        scenes: &scenes,
        folders: &folders(&files),
        backend: &backend,
        pool: &pool,
        sink: Sink {
            out: &a.out,
            file: Mutex::new(file),
            fresh: Mutex::new(Vec::new()),
            bar: &bar,
            shard: a.shard.map(|s| format!("{}/{}", s.k, s.n)),
        },
    };
    let mut result = Ok(());
    for (l, level) in levels.iter().enumerate() {
        // On the GPU the PHIS searches run in lock-step waves, one batch per
        // layer across a wave; everything else runs pair by pair.
        let (lockstep, single): (Vec<Pair>, Vec<Pair>) = todo
            .iter()
            .filter(|t| t.0 == l)
            .map(|&(_, i, p)| (i, p))
            .partition(|(_, p)| backend.is_gpu() && is_phis(p));
        let lockstep: Vec<&Pair> = lockstep.iter().collect();
        let single: Vec<&Pair> = single.iter().collect();
        result = runner
            .waves(level, &lockstep, a.wave as usize, &mut stages)
            .and_then(|()| runner.pairs(level, &single, &mut stages));
        if result.is_err() {
            break;
        }
    }
    bar.finish_and_clear();
    result?;
    let sink = runner.sink;
    let fresh = sink.fresh.into_inner().unwrap_or_default();
    lines.extend(fresh);
    // Lines were appended as pairs finished; once all are in, the file is
    // put in the run's fixed order, so a resumed run and a fresh one give the
    // same file (planning times aside).
    let rank: std::collections::HashMap<PairKey, usize> = (0..levels.len())
        .flat_map(|l| (0..scenes.len()).flat_map(move |i| planners.iter().map(move |p| (l, i, p))))
        .enumerate()
        .map(|(k, (l, i, p))| {
            let key = (
                files[i].display().to_string(),
                p.to_string(),
                conditions[l].clone(),
            );
            (key, k)
        })
        .collect();
    lines.sort_by_key(|l| {
        key(l)
            .and_then(|k| rank.get(&k).copied())
            .unwrap_or(usize::MAX)
    });
    rewrite(&a.out, &lines)?;
    let table = summarise(&lines, &a.planners);
    if let Some(dir) = &a.report {
        write_report(dir, &table, &a.planners)?;
    }
    if a.json {
        super::print_json(&serde_json::to_value(&table).unwrap_or(Value::Null));
    } else {
        print_table(&table);
    }
    stages.total = started.elapsed();
    say!("bench", "{stages}");
    say!("bench", "results: {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}

fn progress_bar(len: usize) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed_precise} eta {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A scene index and a planner name.
type Pair<'a> = (usize, &'a String);

/// What running pairs needs, shared by the lock-step waves and the rest.
struct Runner<'a> {
    scenes: &'a [(PathBuf, Scene)],
    /// The table folder of each scene.
    folders: &'a [String],
    backend: &'a Backend,
    pool: &'a rayon::ThreadPool,
    sink: Sink<'a>,
}

impl Runner<'_> {
    /// Plans the PHIS pairs in lock-step waves of `size` searches; each
    /// wave's plans are executed and recorded before the next wave starts.
    fn waves(
        &self,
        level: &Level,
        pairs: &[&Pair],
        size: usize,
        stages: &mut Stages,
    ) -> phpush::Result<()> {
        let waves: Vec<_> = pairs.chunks(size.max(1)).collect();
        for (k, wave) in waves.iter().enumerate() {
            self.sink.bar.set_message(format!(
                "lock-step wave {}/{}: {} PHIS searches on the GPU",
                k + 1,
                waves.len(),
                wave.len()
            ));
            let t = Instant::now();
            let searches = wave
                .iter()
                .filter_map(|&&(i, p)| phis_search(p, &self.scenes[i].1, level.settings))
                .collect();
            let sim = self.backend.sim.as_ref();
            let (plans, stats) = self.pool.install(|| phis_lockstep(searches, sim))?;
            stages.lockstep += t.elapsed();
            stages.lockstep_sim += stats;
            let t = Instant::now();
            let work: Vec<_> = wave
                .iter()
                .zip(plans)
                .map(|(&&(i, p), plan)| (i, p, Some(plan)))
                .collect();
            self.pool
                .install(|| work.par_iter().try_for_each(|w| self.finish(level, w)))?;
            stages.pairs += t.elapsed();
        }
        Ok(())
    }

    /// Plans, executes and records the other pairs, in parallel.
    fn pairs(&self, level: &Level, pairs: &[&Pair], stages: &mut Stages) -> phpush::Result<()> {
        let t = Instant::now();
        let work: Vec<_> = pairs.iter().map(|&&(i, p)| (i, p, None)).collect();
        self.pool
            .install(|| work.par_iter().try_for_each(|w| self.finish(level, w)))?;
        stages.pairs += t.elapsed();
        Ok(())
    }

    /// One pair: plan (unless a lock-step wave already did), execute, record.
    fn finish(
        &self,
        level: &Level,
        &(i, name, ref plan): &(usize, &String, Option<Plan>),
    ) -> phpush::Result<()> {
        let (path, scene) = &self.scenes[i];
        let planner = planner_by_name(name)?;
        let ctx = Context {
            sim: self.backend.sim.as_ref(),
            info: &self.backend.info,
            settings: &level.settings,
            opts: &level.opts,
        };
        let planned;
        let plan = match plan {
            Some(p) => p,
            None => {
                planned = planner.plan(scene, ctx.sim, &level.settings)?;
                &planned
            }
        };
        let doc = report(scene, path, planner.as_ref(), plan, &ctx)?;
        self.sink.record(&self.folders[i], &scene.name, doc)
    }
}

/// Where finished pairs go: one flushed JSONL line each, and the table.
struct Sink<'a> {
    out: &'a Path,
    file: Mutex<std::fs::File>,
    fresh: Mutex<Vec<Value>>,
    bar: &'a ProgressBar,
    /// `K/N` when the run is one shard of N.
    shard: Option<String>,
}

impl Sink<'_> {
    fn record(&self, folder: &str, scene_name: &str, mut doc: Value) -> phpush::Result<()> {
        doc["folder"] = Value::String(folder.to_string());
        if let Some(s) = &self.shard {
            doc["shard"] = Value::String(s.clone());
        }
        let text = serde_json::to_string(&doc).map_err(|e| Error::Input(e.to_string()))?;
        {
            let mut f = self
                .file
                .lock()
                .map_err(|_| Error::Input("results file lock poisoned".into()))?;
            // One write per line, so a kill leaves at most one partial line.
            f.write_all(format!("{text}\n").as_bytes())
                .and_then(|_| f.flush())
                .map_err(|e| Error::io(self.out, e))?;
        }
        self.bar.set_message(format!(
            "{scene_name} {}",
            doc["planner"].as_str().unwrap_or("")
        ));
        self.bar.inc(1);
        if let Ok(mut v) = self.fresh.lock() {
            v.push(doc);
        }
        Ok(())
    }
}

/// Where a bench's wall time went, so a GPU run shows what the kernel could
/// not speed up (start-up, the CPU side of the searches, execution on rapier).
#[derive(Default)]
struct Stages {
    backend: Duration,
    lockstep: Duration,
    lockstep_sim: LockstepStats,
    pairs: Duration,
    total: Duration,
}

impl std::fmt::Display for Stages {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "wall time: {:.3} s = loading and backend start {:.3} s + lock-step PHIS planning {:.3} s + other planning and execution on rapier {:.3} s (+ table {:.3} s)",
            self.total.as_secs_f64(),
            self.backend.as_secs_f64(),
            self.lockstep.as_secs_f64(),
            self.pairs.as_secs_f64(),
            self.total
                .saturating_sub(self.backend + self.lockstep + self.pairs)
                .as_secs_f64(),
        )?;
        let s = &self.lockstep_sim;
        if s.batches > 0 {
            write!(
                f,
                "; lock-step: {} batches, {} rollouts, {:.3} s in the simulator",
                s.batches,
                s.rollouts,
                s.simulator_time.as_secs_f64()
            )?;
        }
        Ok(())
    }
}

/// The table's folder of each scene file: its directory with the part every
/// file's directory shares taken off (`scenes/random` is `random` when
/// `scenes` is what was given, and `easy/random` stays apart from
/// `hard/random`); where that leaves nothing, the directory's own name.
pub fn folders(files: &[PathBuf]) -> Vec<String> {
    let dirs: Vec<Vec<String>> = files
        .iter()
        .map(|f| {
            f.parent()
                .map(|d| {
                    d.components()
                        .filter(|c| !matches!(c, std::path::Component::CurDir))
                        .map(|c| c.as_os_str().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default()
        })
        .collect();
    let shared = dirs.first().map_or(0, |first| {
        (0..first.len())
            .take_while(|&k| dirs.iter().all(|d| d.get(k) == first.get(k)))
            .count()
    });
    dirs.iter()
        .map(|d| {
            if d.len() > shared {
                d[shared..].join("/")
            } else {
                d.last().cloned().unwrap_or_else(|| ".".into())
            }
        })
        .collect()
}

/// What makes a result line one run: the scene, the planner and the
/// conditions (noise, open or closed loop), so a resume or a merge keeps
/// the lines of each noise level apart.
pub type PairKey = (String, String, String);

/// The key of a result line; `None` for a line that is not one.
pub fn key(v: &Value) -> Option<PairKey> {
    Some((
        v["scene"].as_str()?.to_string(),
        v["planner"].as_str()?.to_string(),
        condition(v),
    ))
}

/// A line's noise and loop, as the table prints them: σ_p/σ_a in mm
/// (one number when they are equal), and "closed" for a closed loop.
pub fn condition(v: &Value) -> String {
    let mm = |k: &str| v["noise"][k].as_f64().unwrap_or(0.0) * 1e3;
    let (p, a) = (mm("pose"), mm("actuation"));
    let mut c = if p == a {
        format!("{p}")
    } else {
        format!("{p}/{a}")
    };
    if v["closed_loop"].as_bool() == Some(true) {
        c.push_str(" closed");
    }
    c
}

/// The lines of `path` that parse and name a scene and planner; others (a
/// line cut short by a kill) are dropped so they are run again.
pub fn read_valid(path: &Path) -> phpush::Result<Vec<Value>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(path, e)),
    };
    let mut seen = HashSet::new();
    Ok(text
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter(|v| key(v).is_some_and(|k| seen.insert(k)))
        .collect())
}

/// The lines of `path` a resume keeps: made with this run's settings
/// (`fingerprint`), on one of its scenes as it is now. If any other line is
/// there, the file is first copied aside whole, so nothing is lost.
fn resumable(
    path: &Path,
    scenes: &[(PathBuf, Scene)],
    fingerprint: &Value,
) -> phpush::Result<Vec<Value>> {
    let lines = read_valid(path)?;
    let hashes: std::collections::HashMap<String, String> = scenes
        .iter()
        .map(|(p, s)| (p.display().to_string(), s.content_hash()))
        .collect();
    let matches = |l: &Value| {
        &l["run"]["fingerprint"] == fingerprint
            && l["scene"]
                .as_str()
                .and_then(|s| hashes.get(s))
                .is_some_and(|h| l["scene_hash"].as_str() == Some(h.as_str()))
    };
    let (keep, other): (Vec<Value>, Vec<Value>) = lines.into_iter().partition(matches);
    if !other.is_empty() {
        let backup = backup_name(path);
        std::fs::copy(path, &backup).map_err(|e| Error::io(&backup, e))?;
        say!(
            "bench",
            "{}: {} lines came from other settings, another version or other (or changed) scenes; \
             they are not resumed (the whole file was copied to {} first)",
            path.display(),
            other.len(),
            backup.display()
        );
    }
    Ok(keep)
}

fn backup_name(path: &Path) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut backup = path.as_os_str().to_owned();
    backup.push(format!(".{secs}.bak"));
    PathBuf::from(backup)
}

/// A fresh run never overwrites earlier results: a non-empty `path` is moved
/// aside to `path.<unix seconds>.bak` first.
fn keep_old_results(path: &Path) -> phpush::Result<()> {
    let has_results = std::fs::metadata(path).is_ok_and(|m| m.len() > 0);
    if !has_results {
        return Ok(());
    }
    let backup = backup_name(path);
    std::fs::rename(path, &backup).map_err(|e| Error::io(path, e))?;
    say!(
        "bench",
        "{} had results from an earlier run; kept them as {} (use --resume to continue a run)",
        path.display(),
        backup.display()
    );
    Ok(())
}

/// A σ that sorts, for grouping rows by noise level.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sigma(f64);

impl Eq for Sigma {}

impl PartialOrd for Sigma {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Sigma {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// One row of the paper's table.
#[derive(Debug, serde::Serialize)]
pub struct Row {
    folder: String,
    planner: String,
    /// Noise (mm, σ_p/σ_a or one number) and loop of the runs, as [`condition`].
    condition: String,
    /// σ_p (m), for the robustness chart.
    sigma: f64,
    /// The trials replanned after every push.
    closed_loop: bool,
    scenes: usize,
    /// Success on the run's evaluator (`evaluator`).
    success_rate: f64,
    /// The evaluator that judged `success_rate`.
    evaluator: String,
    /// Success judged by rapier2d and by rapier3d.
    success_2d: Option<f64>,
    success_3d: Option<f64>,
    /// Share of plans on which the two verdicts agree.
    verdicts_agree: Option<f64>,
    /// Mean success rate of the trials under noise (when every line has them).
    success_under_noise: Option<f64>,
    /// Trials run per plan, when all lines ran the same number.
    trials: Option<u64>,
    mean_actions: Option<f64>,
    mean_planning_s: f64,
    median_planning_s: f64,
    mean_execution_s: Option<f64>,
}

/// The table per scene folder and planner, in planner order.
pub fn summarise(lines: &[Value], planners: &[String]) -> Vec<Row> {
    let mut groups: BTreeMap<(String, usize, Sigma, String), Vec<&Value>> = BTreeMap::new();
    for l in lines {
        let (Some(f), Some(p)) = (l["folder"].as_str(), l["planner"].as_str()) else {
            continue;
        };
        let order = planners.iter().position(|x| x == p).unwrap_or(usize::MAX);
        let sigma = Sigma(l["noise"]["pose"].as_f64().unwrap_or(0.0));
        groups
            .entry((f.to_string(), order, sigma, condition(l)))
            .or_default()
            .push(l);
    }
    groups
        .into_iter()
        .map(|((folder, _, sigma, condition), g)| {
            let ok: Vec<&&Value> = g
                .iter()
                .filter(|v| v["success"].as_bool() == Some(true))
                .collect();
            let mean =
                |xs: Vec<f64>| (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64);
            let mut plan: Vec<f64> = g
                .iter()
                .filter_map(|v| v["planning_time_s"].as_f64())
                .collect();
            plan.sort_by(f64::total_cmp);
            let verdict = |e: &str| -> Vec<bool> {
                g.iter()
                    .filter_map(|v| v["verdicts"][e]["success"].as_bool())
                    .collect()
            };
            let (v2, v3) = (verdict("2d"), verdict("3d"));
            let rate = |v: &[bool]| {
                (v.len() == g.len() && !v.is_empty())
                    .then(|| v.iter().filter(|&&b| b).count() as f64 / v.len() as f64)
            };
            let agree = (v2.len() == g.len() && v3.len() == g.len() && !g.is_empty()).then(|| {
                v2.iter().zip(&v3).filter(|(a, b)| a == b).count() as f64 / g.len() as f64
            });
            let rates: Vec<f64> = g
                .iter()
                .filter_map(|v| v["success_rate"].as_f64())
                .collect();
            let trials: HashSet<u64> = g.iter().filter_map(|v| v["trials"].as_u64()).collect();
            Row {
                condition,
                sigma: sigma.0,
                closed_loop: g[0]["closed_loop"].as_bool() == Some(true),
                success_under_noise: (rates.len() == g.len()).then(|| mean(rates)).flatten(),
                trials: (trials.len() == 1)
                    .then(|| trials.into_iter().next())
                    .flatten(),
                evaluator: g[0]["evaluator"].as_str().unwrap_or("2d").to_string(),
                success_2d: rate(&v2),
                success_3d: rate(&v3),
                verdicts_agree: agree,
                planner: g[0]["planner"].as_str().unwrap_or("?").to_string(),
                folder,
                scenes: g.len(),
                success_rate: ok.len() as f64 / g.len() as f64,
                mean_actions: mean(
                    ok.iter()
                        .map(|v| v["actions"].as_array().map_or(0, Vec::len) as f64)
                        .collect(),
                ),
                mean_planning_s: mean(plan.clone()).unwrap_or(0.0),
                median_planning_s: plan.get(plan.len() / 2).copied().unwrap_or(0.0),
                mean_execution_s: mean(
                    ok.iter()
                        .filter_map(|v| v["execution_time_s"].as_f64())
                        .collect(),
                ),
            }
        })
        .collect()
}

/// The table as Markdown.
pub fn print_table(rows: &[Row]) {
    print!("{}", table_markdown(rows));
}

/// The table as Markdown text.
pub fn table_markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| folder | planner | noise (mm) | scenes | success | 3d | 2d | verdicts agree | success under noise | mean actions | mean planning (s) | median planning (s) | mean execution (s) |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let opt = |v: Option<f64>, p: usize| v.map_or("–".to_string(), |x| format!("{x:.p$}"));
    let pct = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{:.0}%", 100.0 * x));
    for r in rows {
        out += &format!(
            "| {} | {} | {} | {} | {:.0}% ({}) | {} | {} | {} | {} | {} | {:.3} | {:.3} | {} |\n",
            r.folder,
            r.planner,
            r.condition,
            r.scenes,
            100.0 * r.success_rate,
            r.evaluator,
            pct(r.success_3d),
            pct(r.success_2d),
            pct(r.verdicts_agree),
            match (r.success_under_noise, r.trials) {
                (Some(x), Some(k)) => format!("{:.0}% ({k} trials)", 100.0 * x),
                (x, _) => pct(x),
            },
            opt(r.mean_actions, 2),
            r.mean_planning_s,
            r.median_planning_s,
            opt(r.mean_execution_s, 1),
        );
    }
    out
}

/// A chart's file stem, title, y label and the value it takes from a row.
type ChartSpec = (
    &'static str,
    &'static str,
    &'static str,
    fn(&Row) -> Option<f64>,
);

/// Writes DIR/report.md and the four bar charts of the paper's Figs. 10–12.
pub fn write_report(dir: &Path, rows: &[Row], planners: &[String]) -> phpush::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut folders: Vec<String> = rows.iter().map(|r| r.folder.clone()).collect();
    folders.dedup();
    let series: Vec<String> = planners
        .iter()
        .filter(|p| rows.iter().any(|r| &r.planner == *p))
        .cloned()
        .collect();
    let charts: [ChartSpec; 4] = [
        ("success", "Success rate", "success (%)", |r| {
            Some(100.0 * r.success_rate)
        }),
        ("actions", "Mean actions over successes", "pushes", |r| {
            r.mean_actions
        }),
        ("planning", "Mean planning time", "planning time (s)", |r| {
            Some(r.mean_planning_s)
        }),
        (
            "execution",
            "Mean execution time over successes",
            "execution time (s)",
            |r| r.mean_execution_s,
        ),
    ];
    let mut md = format!("# Benchmark report\n\n{}\n", table_markdown(rows));
    for (file, title, y_label, value) in charts {
        let values = folders
            .iter()
            .map(|f| {
                series
                    .iter()
                    .map(|p| {
                        rows.iter()
                            .find(|r| &r.folder == f && &r.planner == p)
                            .and_then(value)
                    })
                    .collect()
            })
            .collect();
        let chart = BarChart {
            title: title.into(),
            y_label: y_label.into(),
            groups: folders.clone(),
            series: series.clone(),
            values,
        };
        let path = dir.join(format!("{file}.svg"));
        std::fs::write(&path, bar_chart(&chart)?).map_err(|e| Error::io(&path, e))?;
        md += &format!("\n![{title}]({file}.svg)\n");
    }
    if let Some(chart) = robustness_chart(rows, planners) {
        let path = dir.join("robustness.svg");
        std::fs::write(&path, line_chart(&chart)?).map_err(|e| Error::io(&path, e))?;
        md += "\n![Success against noise](robustness.svg)\n";
    }
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(|e| Error::io(&path, e))?;
    say!("bench", "report: {}", path.display());
    Ok(())
}

/// Success against σ per planner, open and closed loop, over every folder
/// (weighted by scenes): the trials' success under noise, or the nominal
/// success where no trials ran (σ = 0, open loop). `None` unless the rows
/// cover more than one σ.
fn robustness_chart(rows: &[Row], planners: &[String]) -> Option<LineChart> {
    let mut sigmas: Vec<f64> = rows.iter().map(|r| r.sigma).collect();
    sigmas.sort_by(f64::total_cmp);
    sigmas.dedup();
    if sigmas.len() < 2 {
        return None;
    }
    let mut series = Vec::new();
    for p in planners {
        for closed in [false, true] {
            let pts: Vec<(f64, f64)> = sigmas
                .iter()
                .filter_map(|&s| {
                    let at: Vec<&Row> = rows
                        .iter()
                        .filter(|r| &r.planner == p && r.closed_loop == closed && r.sigma == s)
                        .collect();
                    let n: usize = at.iter().map(|r| r.scenes).sum();
                    let ok: f64 = at
                        .iter()
                        .map(|r| r.scenes as f64 * r.success_under_noise.unwrap_or(r.success_rate))
                        .sum();
                    (n > 0).then(|| (s * 1e3, 100.0 * ok / n as f64))
                })
                .collect();
            if !pts.is_empty() {
                let name = if closed {
                    format!("{p} (closed loop)")
                } else {
                    p.clone()
                };
                series.push((name, pts));
            }
        }
    }
    Some(LineChart {
        title: "Success under noise".into(),
        x_label: "σ_p = σ_a (mm)".into(),
        y_label: "success (%)".into(),
        series,
    })
}

/// `--shard K/N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    k: usize,
    n: usize,
}

impl Shard {
    /// True when pair number `index` (0-based, in canonical order) is this shard's.
    pub fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' is not K/N with 1 ≤ K ≤ N (for example 2/8)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}
