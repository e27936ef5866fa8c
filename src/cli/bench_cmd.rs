use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{HumanDuration, ProgressBar, ProgressStyle};

use phpush::backend::select;
use phpush::bench::{
    BenchSettings, Progress, Shard, default_jobs, discover, summarise, table_markdown, write_report,
};
use phpush::error::Error;
use phpush::planner::{PLANNERS, default_planners, planner_names};
use phpush::report::{RunOptions, RunSettings, SolveReport};

/// Runs every scene × planner, appending one JSONL line per finished pair,
/// and prints the paper's table per scene folder and planner.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene files or directories (searched recursively).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = default_planners().map(str::to_string),
        help = format!(
            "Comma-separated planners, of {}; {} run only when named (the robust planners and phim plan many worlds at a time)",
            planner_names().collect::<Vec<_>>().join(", "),
            PLANNERS.iter().filter(|p| !p.default).map(|p| p.name).collect::<Vec<_>>().join(", "),
        )
    )]
    planners: Vec<String>,
    /// JSONL results file; each finished pair is appended and flushed at once
    /// (one line per pair, every field: docs/results.md).
    #[arg(long, default_value = "results.jsonl")]
    out: PathBuf,
    /// Keep the valid lines already in --out and run only the missing pairs;
    /// a half-written last line is dropped and redone.
    #[arg(long)]
    resume: bool,
    /// With --resume: set aside the lines of --out that are not results (a
    /// cut-short last line aside) or repeat a pair with another result, with
    /// a copy of the file first; without it such a file is refused.
    #[arg(long, requires = "resume")]
    skip_bad_lines: bool,
    /// Pairs run at once (default: the number of cores). The run starts as
    /// many worker threads as there are cores (or RAYON_NUM_THREADS), and at
    /// least this many; a pair's simulator batches use the threads no other
    /// pair holds, so --jobs 1 times each planner alone on all of them.
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only shard K of N (1-based): every N-th scene × planner pair in the
    /// fixed order scenes (sorted paths) × planners, starting at the K-th.
    /// Combine the shards' JSONL files with `phpush merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    #[command(flatten)]
    opts: RunOptions,
    /// Robustness curve: run everything at each of these noise levels
    /// (σ_p = σ_a, m; comma-separated, e.g. 0,0.0025,0.005,0.01,0.02), with
    /// --trials trials each; --report then adds a chart of success against σ.
    #[arg(long, value_delimiter = ',', value_name = "SIGMAS")]
    noise: Option<Vec<f64>>,
    /// Also write DIR/report.md (the table), one SVG bar chart each for
    /// success rate, mean actions, planning time and execution time, and
    /// DIR/report.html, a page a browser opens from disk: the table sortable
    /// and filtered, the charts, a card per result with its plan animated,
    /// and the failures by reason.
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
    /// Record every pair's 3D episodes for the Rerun viewer in DIR:
    /// DIR/FOLDER/SCENE.PLANNER.rrd, trial K beside it as
    /// SCENE.PLANNER.trial-K.rrd. Needs phpush built with `--features rerun`.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
}

/// The global pool's size as rayon would choose it (RAYON_NUM_THREADS, else
/// every core), found without starting that pool.
fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n: &usize| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The settings of each level a run covers: the flags as given, or one
/// level per `--noise` value.
fn levels(a: &Args) -> phpush::Result<Vec<RunSettings>> {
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
                .map(|s| RunOptions {
                    pose_noise: s,
                    actuation_noise: s,
                    ..a.opts.clone()
                })
                .collect()
        }
    };
    opts.iter().map(RunOptions::run_settings).collect()
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let started = Instant::now();
    // Not `BenchSettings::default()`: its thread count would start rayon's
    // global pool before the run sizes it.
    let jobs = a.jobs.unwrap_or_else(default_jobs);
    let settings = BenchSettings {
        planners: a.planners.clone(),
        levels: levels(&a)?,
        resume: a.resume,
        skip_bad_lines: a.skip_bad_lines,
        jobs,
        threads: default_threads().max(jobs),
        shard: a.shard,
        wave: a.wave as usize,
        record: a.record.clone(),
    };
    settings.validate()?;
    if let Some(dir) = &a.report {
        // Made now, so a report path that cannot be written fails before the run.
        phpush::output::make_folder(dir)?;
    }
    let mut scenes = discover(&a.scenes)?;
    for e in &mut scenes {
        a.opts.apply_to(&mut e.scene);
    }
    // The run's pool has at least `jobs` threads; the global one is sized to
    // match, so the backend's adapter line names the threads it runs on. An
    // already started global pool keeps its size.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .build_global();
    let backend = select(a.opts.backend, a.opts.physics()?)?;
    let loaded = started.elapsed();
    say!(
        "bench",
        "backend: {} ({}); {}",
        backend.info.kind,
        backend.info.adapter,
        backend.info.reason
    );
    let bar = Bar::new(&a.out);
    let result = phpush::bench::run(&scenes, &backend, &a.out, &settings, &bar);
    bar.bar.finish_and_clear();
    let mut done = result?;
    let table = summarise(&done.lines, &a.planners);
    if let Some(dir) = &a.report {
        let c = phpush::bench::calibration(&done.lines, super::CALIBRATION_BINS);
        let pictured = scenes
            .iter()
            .map(|e| (e.path.display().to_string(), (e.scene.clone(), None)))
            .collect();
        write_report(dir, &table, &a.planners, c.as_ref(), &done.lines, &pictured)?;
    }
    if a.json {
        super::print_json(&table)?;
    } else {
        super::out::print(&table_markdown(&table))?;
        super::print_calibration(&done.lines)?;
    }
    done.stages.backend = loaded;
    done.stages.total = started.elapsed();
    say!("bench", "{}", done.stages);
    say!("bench", "results: {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}

/// How often a run whose stderr is not a terminal (a log file, CI) says
/// how far it is, where no bar is drawn.
const PLAIN_EVERY: Duration = Duration::from_secs(30);

/// The run's progress on stderr: a bar, and the last pair finished; where
/// stderr is not a terminal, a line every [`PLAIN_EVERY`] and one at the end.
struct Bar<'a> {
    bar: ProgressBar,
    out: &'a std::path::Path,
    /// When the last plain line was written; `None` on a terminal.
    plain: Option<Mutex<Instant>>,
}

impl<'a> Bar<'a> {
    fn new(out: &'a std::path::Path) -> Self {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed_precise} eta {eta} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let plain = (!std::io::stderr().is_terminal()).then(|| Mutex::new(Instant::now()));
        Bar { bar, out, plain }
    }

    /// The plain line, when one is due.
    fn plain_line(&self) {
        let Some(last) = &self.plain else { return };
        let (done, all) = (self.bar.position(), self.bar.length().unwrap_or(0));
        let Ok(mut last) = last.lock() else { return };
        if done < all && last.elapsed() < PLAIN_EVERY {
            return;
        }
        *last = Instant::now();
        let left = if done < all {
            format!(", about {} left", HumanDuration(self.bar.eta()))
        } else {
            String::new()
        };
        say!(
            "bench",
            "{done} of {all} pairs done in {}{left}",
            HumanDuration(self.bar.elapsed())
        );
    }
}

impl Progress for Bar<'_> {
    fn start(&self, pairs: usize, done: usize) {
        say!(
            "bench",
            "{pairs} pairs to run, {done} already in {}",
            self.out.display()
        );
        self.bar.set_length(pairs as u64);
        self.bar.reset_elapsed();
    }

    fn message(&self, msg: &str) {
        // A lock-step wave finishes no pair until its searches are done,
        // so a log says when one starts.
        if self.plain.is_some() {
            say!("bench", "{msg}");
        }
        self.bar.set_message(msg.to_string());
    }

    fn finished(&self, r: &SolveReport) {
        let name = std::path::Path::new(&r.scene)
            .file_stem()
            .map_or_else(|| r.scene.clone(), |s| s.to_string_lossy().into_owned());
        self.bar.set_message(format!("{name} {}", r.planner));
        self.bar.inc(1);
        self.plain_line();
    }
}
