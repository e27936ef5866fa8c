//! The runner: every scene × planner × noise level, PHIS searches in
//! lock-step waves on the GPU, each finished pair appended to the results
//! file at once.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::backend::Backend;
use crate::error::{Error, Result};
use crate::planner::{
    LockstepStats, Plan, default_planners, is_lockstep, lockstep, lockstep_search, planner_by_name,
};
use crate::record::Recording;
use crate::report::{Context, RunSettings, SolveReport, judge};

use super::discover::SceneEntry;
use super::keys::{PairKey, Shard, condition, key};
use super::store::{ResultsLock, keep_old_results, keys, resumable, rewrite};

/// How a bench run goes, besides its scenes and its results file.
#[derive(Clone, Debug)]
pub struct BenchSettings {
    /// Planner names, in the table's order.
    pub planners: Vec<String>,
    /// The noise levels (or any other settings): each runs every pair.
    pub levels: Vec<RunSettings>,
    /// Keep the valid lines already in the results file that the same
    /// settings made on the same scenes, and run only the missing pairs.
    pub resume: bool,
    /// On a resume, set apart the lines of the results file that are not
    /// result lines (a cut-short last line aside) or that repeat a pair
    /// with another result, with a copy of the file; without it such a
    /// file is refused, naming its lines.
    pub skip_bad_lines: bool,
    /// Pairs run at once.
    pub jobs: usize,
    /// Worker threads: the pairs in flight and the simulator batches inside
    /// each share them (at least `jobs` are started). With fewer pairs
    /// than threads each pair's batches get the spare ones, so `jobs: 1`
    /// times every planner alone on all of them.
    pub threads: usize,
    /// Run only this shard of the pairs.
    pub shard: Option<Shard>,
    /// PHIS searches planned together on the GPU: each layer of a wave is
    /// one simulator batch across its searches, and a wave's results are
    /// written before the next starts.
    pub wave: usize,
    /// Record every pair's 3D episodes for Rerun in this folder
    /// ([`crate::record::bench_path`]; the `rerun` feature).
    pub record: Option<PathBuf>,
}

/// Most pairs a run may take at once (`--jobs`): far beyond any machine's
/// cores, and low enough that spawning their threads cannot exhaust the
/// process's.
pub const MAX_JOBS: usize = 1024;

impl BenchSettings {
    /// Checks the planners (known, each named once), `jobs` and every
    /// level; a bad one is a usage error that names its flag.
    pub fn validate(&self) -> Result<()> {
        for (k, p) in self.planners.iter().enumerate() {
            planner_by_name(p)?;
            if self.planners[..k].contains(p) {
                return Err(Error::Input(format!(
                    "--planners names {p} twice; every pair would be counted twice"
                )));
            }
        }
        if !(1..=MAX_JOBS).contains(&self.jobs) {
            return Err(Error::Input(format!(
                "--jobs must be between 1 and {MAX_JOBS}, got {}",
                self.jobs
            )));
        }
        if self.wave == 0 {
            return Err(Error::Input("--wave must be at least 1".into()));
        }
        if let Some(dir) = &self.record {
            crate::record::check_target(dir, true)?;
        }
        Ok(())
    }
}

/// Pairs run at once unless told: one per core.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Default for BenchSettings {
    fn default() -> Self {
        BenchSettings {
            planners: default_planners().map(str::to_string).collect(),
            levels: vec![RunSettings::default()],
            resume: false,
            skip_bad_lines: false,
            jobs: default_jobs(),
            threads: rayon::current_num_threads(),
            shard: None,
            wave: 1024,
            record: None,
        }
    }
}

/// What a long run tells its user as it goes; every method may be left out.
pub trait Progress: Sync {
    /// The run starts `pairs` pairs; `done` were already in the results file.
    fn start(&self, _pairs: usize, _done: usize) {}
    /// What the run is doing now.
    fn message(&self, _msg: &str) {}
    /// A pair finished and was written.
    fn finished(&self, _report: &SolveReport) {}
}

/// A run that says nothing.
pub struct Quiet;

impl Progress for Quiet {}

/// Where a bench's wall time went, so a GPU run shows what the kernel could
/// not speed up (start-up, the CPU side of the searches, execution).
#[derive(Clone, Debug, Default)]
pub struct Stages {
    /// Loading and backend start (set by the caller).
    pub backend: Duration,
    /// Lock-step PHIS planning.
    pub lockstep: Duration,
    /// The lock-step searches' simulator batches.
    pub lockstep_sim: LockstepStats,
    /// Where the GPU backend's computed substeps ran, device or CPU copy.
    pub device_split: Option<crate::sim::DeviceSplit>,
    /// Other planning, and execution.
    pub pairs: Duration,
    /// The whole run (set by the caller).
    pub total: Duration,
}

impl std::fmt::Display for Stages {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "wall time: {:.3} s = loading and backend start {:.3} s + lock-step planning {:.3} s + other planning and execution on rapier {:.3} s (+ table {:.3} s)",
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
        if let Some(d) = self.device_split.filter(|d| d.cpu_copy > 0) {
            write!(
                f,
                "; {:.2}% of the kernel's computed substeps ran on its CPU copy",
                100.0 * d.cpu_copy as f64 / (d.device + d.cpu_copy) as f64
            )?;
        }
        Ok(())
    }
}

/// What a finished run gives.
#[derive(Clone, Debug, Default)]
pub struct BenchOutcome {
    /// Every line of the results file, in the run's fixed order.
    pub lines: Vec<SolveReport>,
    /// Pairs run now.
    pub ran: usize,
    /// Pairs kept from the file by a resume.
    pub resumed: usize,
    /// Where the time went.
    pub stages: Stages,
}

/// Runs every scene × planner × level not yet in `out`, appending one
/// flushed JSON line per finished pair, then rewrites `out` in the run's
/// fixed order. A kill loses at most the pairs in flight (and on the GPU
/// one lock-step wave); `resume` picks up from there.
pub fn run(
    scenes: &[SceneEntry],
    backend: &Backend,
    out: &Path,
    settings: &BenchSettings,
    progress: &dyn Progress,
) -> Result<BenchOutcome> {
    settings.validate()?;
    let Some(first) = settings.levels.first() else {
        return Ok(BenchOutcome::default());
    };
    let inputs: Vec<&Path> = scenes.iter().map(|e| e.path.as_path()).collect();
    crate::output::apart_from_inputs(out, &inputs, true)?;
    let _lock = ResultsLock::take(out)?;
    let mut lines = if settings.resume {
        let expected = first.fields(backend.info.kind).record();
        resumable(out, scenes, &expected.fingerprint, settings.skip_bad_lines)?
    } else {
        keep_old_results(out)?;
        Vec::new()
    };
    rewrite(out, &lines)?;
    let done = keys(&lines);
    let order = canonical_order(scenes, settings);
    let todo: Vec<(usize, usize, &str)> = order
        .iter()
        .enumerate()
        .filter(|(k, _)| settings.shard.is_none_or(|s| s.owns(*k)))
        .filter(|(_, (key, _))| !done.contains(key))
        .map(|(_, (_, pair))| *pair)
        .collect();
    progress.start(todo.len(), done.len());
    let file = OpenOptions::new()
        .append(true)
        .open(out)
        .map_err(|e| Error::io(out, e))?;
    let jobs = settings.jobs.max(1);
    let threads = settings.threads.max(jobs);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Input(format!("cannot start {threads} threads: {e}")))?;
    let runner = Runner {
        scenes,
        backend,
        pool: &pool,
        jobs,
        record: settings
            .record
            .as_deref()
            .map(|d| (d, settings.levels.len() > 1)),
        sink: Sink {
            out,
            file: Mutex::new(file),
            fresh: Mutex::new(Vec::new()),
            progress,
            shard: settings.shard.map(|s| s.to_string()),
        },
    };
    let mut stages = Stages::default();
    for (l, level) in settings.levels.iter().enumerate() {
        // On the GPU the PHIS and PHIM searches run in lock-step waves, one
        // simulator call per step across a wave; everything else runs pair
        // by pair.
        let (lockstep, single): (Vec<Pair>, Vec<Pair>) = todo
            .iter()
            .filter(|t| t.0 == l)
            .map(|&(_, i, p)| (i, p))
            .partition(|(_, p)| backend.is_gpu() && is_lockstep(p));
        runner.waves(level, &lockstep, settings.wave, &mut stages)?;
        runner.pairs(level, &single, &mut stages)?;
    }
    stages.device_split = backend.sim.device_split();
    let fresh = runner.sink.fresh.into_inner().unwrap_or_default();
    let resumed = lines.len();
    let ran = fresh.len();
    lines.extend(fresh);
    // Lines were appended as pairs finished; once all are in, the file is
    // put in the run's fixed order, so a resumed run and a fresh one give the
    // same file (planning times aside).
    let rank: std::collections::HashMap<&PairKey, usize> = order
        .iter()
        .enumerate()
        .map(|(k, (key, _))| (key, k))
        .collect();
    lines.sort_by_key(|l| rank.get(&key(l)).copied().unwrap_or(usize::MAX));
    rewrite(out, &lines)?;
    Ok(BenchOutcome {
        lines,
        ran,
        resumed,
        stages,
    })
}

/// Every pair of the run, with its key, in the fixed order levels × scenes
/// × planners that shards split and the results file is sorted in.
fn canonical_order<'a>(
    scenes: &[SceneEntry],
    settings: &'a BenchSettings,
) -> Vec<(PairKey, (usize, usize, &'a str))> {
    let mut order = Vec::new();
    for (l, level) in settings.levels.iter().enumerate() {
        let c = condition(level.noise(), level.closed_loop);
        for (i, s) in scenes.iter().enumerate() {
            for p in &settings.planners {
                let key = PairKey {
                    scene: s.path.display().to_string(),
                    planner: p.clone(),
                    condition: c.clone(),
                };
                order.push((key, (l, i, p.as_str())));
            }
        }
    }
    order
}

/// A scene index and a planner name.
type Pair<'a> = (usize, &'a str);

/// What running pairs needs, shared by the lock-step waves and the rest.
struct Runner<'a> {
    scenes: &'a [SceneEntry],
    backend: &'a Backend,
    pool: &'a rayon::ThreadPool,
    /// Pairs in flight at once.
    jobs: usize,
    sink: Sink<'a>,
    /// The folder of the recordings, and whether their names carry the
    /// noise level (a run of several).
    record: Option<(&'a Path, bool)>,
}

impl Runner<'_> {
    /// Plans the PHIS pairs in lock-step waves of `size` searches; each
    /// wave's plans are executed and recorded before the next wave starts.
    fn waves(
        &self,
        level: &RunSettings,
        pairs: &[Pair],
        size: usize,
        stages: &mut Stages,
    ) -> Result<()> {
        let waves: Vec<_> = pairs.chunks(size.max(1)).collect();
        for (k, wave) in waves.iter().enumerate() {
            self.sink.progress.message(&format!(
                "lock-step wave {}/{}: {} PHIS searches on the GPU",
                k + 1,
                waves.len(),
                wave.len()
            ));
            let t = Instant::now();
            let searches = wave
                .iter()
                .filter_map(|&(i, p)| {
                    lockstep_search(
                        p,
                        &self.scenes[i].scene,
                        level.plan,
                        crate::sim::BackendKind::Gpu,
                    )
                })
                .collect();
            let sim = self.backend.sim.as_ref();
            let (plans, stats) = self.pool.install(|| lockstep(searches, sim))?;
            stages.lockstep += t.elapsed();
            stages.lockstep_sim += stats;
            let t = Instant::now();
            let work: Vec<_> = wave
                .iter()
                .zip(plans)
                .map(|(&(i, p), plan)| (i, p, Some(plan)))
                .collect();
            self.finish_all(level, &work)?;
            stages.pairs += t.elapsed();
        }
        Ok(())
    }

    /// Plans, executes and records the other pairs, in parallel.
    fn pairs(&self, level: &RunSettings, pairs: &[Pair], stages: &mut Stages) -> Result<()> {
        let t = Instant::now();
        let work: Vec<_> = pairs.iter().map(|&(i, p)| (i, p, None)).collect();
        self.finish_all(level, &work)?;
        stages.pairs += t.elapsed();
        Ok(())
    }

    /// [`Runner::finish`] on every pair, `jobs` at a time on the pool.
    fn finish_all(&self, level: &RunSettings, work: &[(usize, &str, Option<Plan>)]) -> Result<()> {
        self.pool.install(|| {
            if self.jobs >= self.pool.current_num_threads() {
                work.par_iter().try_for_each(|w| self.finish(level, w))
            } else {
                // Fewer pairs than threads: a pair's batches take the rest.
                work.chunks(self.jobs)
                    .try_for_each(|c| c.par_iter().try_for_each(|w| self.finish(level, w)))
            }
        })
    }

    /// One pair: plan (unless a lock-step wave already did), execute, record.
    fn finish(
        &self,
        level: &RunSettings,
        &(i, name, ref plan): &(usize, &str, Option<Plan>),
    ) -> Result<()> {
        let entry = &self.scenes[i];
        let planner = planner_by_name(name)?;
        let recording = Recording::new(&entry.scene, name, self.record_path(entry, name, level));
        let ctx = Context {
            sim: self.backend.sim.as_ref(),
            info: &self.backend.info,
            run: level,
            record: recording.recorder(),
        };
        let plan = match plan {
            Some(p) => p.clone(),
            None => planner.plan(&entry.scene, ctx.sim, &level.plan)?,
        };
        let plan = crate::report::checked(&entry.scene, planner.as_ref(), plan, &ctx)?;
        let path = entry.path.display().to_string();
        let mut report = judge(&entry.scene, &path, planner.as_ref(), &plan, &ctx)?;
        report.folder = Some(entry.folder.clone());
        if let Some((_, Some(e))) = recording.outcome() {
            crate::log::note("bench", format!("recording failed: {e}"));
        }
        self.sink.record(report)
    }

    /// Where a pair's recording goes, when the run records.
    fn record_path(
        &self,
        entry: &SceneEntry,
        planner: &str,
        level: &RunSettings,
    ) -> Option<PathBuf> {
        let (dir, by_level) = self.record?;
        let c = by_level.then(|| condition(level.noise(), level.closed_loop));
        let path = crate::record::bench_path(dir, entry, planner, c.as_deref());
        // The scene's folder, one level at a time under the run's.
        let mut d = dir.to_path_buf();
        for part in Path::new(&entry.folder).components() {
            d.push(part);
            if let Err(e) = crate::output::make_folder(&d) {
                crate::log::note("bench", format!("recording failed: {e}"));
                return None;
            }
        }
        Some(path)
    }
}

/// Where finished pairs go: one flushed JSONL line each, and the table.
struct Sink<'a> {
    out: &'a Path,
    file: Mutex<File>,
    fresh: Mutex<Vec<SolveReport>>,
    progress: &'a dyn Progress,
    /// `K/N` when the run is one shard of N.
    shard: Option<String>,
}

impl Sink<'_> {
    fn record(&self, mut report: SolveReport) -> Result<()> {
        report.shard.clone_from(&self.shard);
        let text = report.to_json();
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
        self.progress.finished(&report);
        if let Ok(mut v) = self.fresh.lock() {
            v.push(report);
        }
        Ok(())
    }
}
