use std::path::PathBuf;
use std::process::ExitCode;

use phpush::backend::select;
use phpush::planner::{planner_by_name, planner_names};
use phpush::record::Recording;
use phpush::report::{Context, RunOptions, solve};
use phpush::scene::load_scene;

/// Plans a push sequence for one scene, then executes it on rapier.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene file (format and frames: docs/scene-format.md).
    scene: PathBuf,
    #[arg(long, default_value = "phis+", help = format!("The planner: {}", planner_names().collect::<Vec<_>>().join(", ")))]
    planner: String,
    #[command(flatten)]
    opts: RunOptions,
    /// Print the result as one JSON document (every field, with units:
    /// docs/results.md).
    #[arg(long)]
    json: bool,
    /// Record the 3D episode that judges the plan for the Rerun viewer
    /// (`rerun FILE.rrd`); with trials, trial K goes to FILE.trial-K.rrd.
    /// Needs phpush built with `--features rerun`.
    #[arg(long, value_name = "FILE.rrd")]
    record: Option<PathBuf>,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let settings = a.opts.run_settings()?;
    let planner = planner_by_name(&a.planner)?;
    if let Some(f) = &a.record {
        phpush::record::check_target(f, false)?;
    }
    let mut scene = load_scene(&a.scene)?;
    a.opts.apply_to(&mut scene);
    let backend = select(a.opts.backend, settings.physics)?;
    say!(
        "solve",
        "backend: {} ({}); {}",
        backend.info.kind,
        backend.info.adapter,
        backend.info.reason
    );
    let recording = Recording::new(&scene, &a.planner, a.record.clone());
    let ctx = Context {
        sim: backend.sim.as_ref(),
        info: &backend.info,
        run: &settings,
        record: recording.recorder(),
    };
    let path = a.scene.display().to_string();
    let r = solve(&scene, &path, planner.as_ref(), &ctx)?;
    match recording.outcome() {
        Some((_, Some(e))) => say!("solve", "recording failed: {e}"),
        Some((path, None)) => say!("solve", "recorded: {}", path.display()),
        None => {}
    }
    if a.json {
        super::print_json(&r)?;
    } else {
        let under_noise = r.trials.as_ref().map_or(String::new(), |t| {
            format!(
                ", {:.0}% of {} trials under noise",
                100.0 * t.success_rate,
                t.trials
            )
        });
        // The planner's own estimate beside the trials' measure of it.
        let believed = r.plan_probability.map_or(String::new(), |p| {
            format!(" (at the goal on {:.0}% of its particles)", 100.0 * p)
        });
        let n = r.actions.len();
        let picks = r
            .actions
            .iter()
            .filter(|a| a.primitive == phpush::planner::Primitive::Pick)
            .count();
        let plural =
            |k: usize, one: &str, many: &str| format!("{k} {}", if k == 1 { one } else { many });
        let actions = match picks {
            0 => plural(n, "push", "pushes"),
            _ => format!(
                "{} ({})",
                plural(n, "action", "actions"),
                plural(picks, "pick", "picks")
            ),
        };
        super::out::line(format_args!(
            "{}: {} {} in {actions}{believed}{under_noise}, planning {:.3} s, execution {:.1} s, {} nodes",
            a.scene.display(),
            a.planner,
            if r.success { "succeeded" } else { "failed" },
            r.planning_time_s,
            r.execution_time_s,
            r.nodes_expanded,
        ))?;
    }
    Ok(if r.success {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
