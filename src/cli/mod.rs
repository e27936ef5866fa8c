//! Subcommands of the `phpush` binary, one file each.

/// `eprintln!` for a command: the line starts with `phpush PART:`.
macro_rules! say {
    ($part:expr, $($arg:tt)*) => {
        phpush::log::note($part, format!($($arg)*))
    };
}

mod bench_cmd;
mod bench_sim_cmd;
mod export_cmd;
mod gen_cmd;
mod h0_cmd;
mod inspect_cmd;
mod merge_cmd;
mod out;
mod render_cmd;
mod solve_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Plans pushes that clear a path to a target on a cluttered shelf, with
/// persistent homology choosing which groups of cylinders to push together.
#[derive(Parser, Debug)]
#[command(name = "phpush", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// H0 persistence diagram of 2D points read from a CSV of `x,y` rows.
    H0(h0_cmd::Args),
    /// Path region, H0 diagram, candidate radii and the sweep of every
    /// candidate push of one or more scenes.
    Inspect(inspect_cmd::Args),
    /// Generate a seeded suite of scenes.
    Gen(gen_cmd::Args),
    /// Plan pushes for one scene with one planner, then execute the plan on rapier.
    Solve(solve_cmd::Args),
    /// Every scene × planner: JSONL results and the paper's comparison table.
    Bench(bench_cmd::Args),
    /// Simulator throughput on a batch of candidate pushes from the suite.
    BenchSim(bench_sim_cmd::Args),
    /// Draw a scene, its path region, clusters, persistence diagram and plan as SVG.
    Render(render_cmd::Args),
    /// Combine the JSONL files of sharded bench runs into one table.
    Merge(merge_cmd::Args),
    /// Write a solved plan as a timed tool-tip trajectory in the robot's base frame.
    Export(export_cmd::Args),
}

/// Runs the parsed command; `Err` means bad input (exit code 2).
pub fn run(cli: Cli) -> phpush::Result<ExitCode> {
    match cli.command {
        Command::H0(a) => h0_cmd::run(a),
        Command::Inspect(a) => inspect_cmd::run(a),
        Command::Gen(a) => gen_cmd::run(a),
        Command::Solve(a) => solve_cmd::run(a),
        Command::Bench(a) => bench_cmd::run(a),
        Command::BenchSim(a) => bench_sim_cmd::run(a),
        Command::Render(a) => render_cmd::run(a),
        Command::Merge(a) => merge_cmd::run(a),
        Command::Export(a) => export_cmd::run(a),
    }
}

/// Bins of the calibration table: tenths of the predicted share would hold
/// a handful of plans each on a suite folder.
pub(crate) const CALIBRATION_BINS: usize = 5;

/// Prints how well `plan_probability_3d` predicted the trials, after the
/// table, where lines have both (a plan checked in 3D, with noise).
pub(crate) fn print_calibration(lines: &[phpush::report::SolveReport]) -> phpush::Result<()> {
    match phpush::bench::calibration(lines, CALIBRATION_BINS) {
        Some(c) => out::print(&format!("\n{}", phpush::bench::calibration_markdown(&c))),
        None => Ok(()),
    }
}

/// Prints one JSON document on stdout.
pub(crate) fn print_json(value: &impl serde::Serialize) -> phpush::Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| phpush::Error::Input(format!("could not encode JSON: {e}")))?;
    out::line(text)
}
