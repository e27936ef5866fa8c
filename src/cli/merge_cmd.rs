use std::path::PathBuf;
use std::process::ExitCode;

use phpush::bench::{merge, summarise, table_markdown, write_report};

/// Combines the JSONL files of `bench --shard` runs (or any bench runs) into
/// one results file and one table. A pair present in several files with the
/// same result is taken once; a line that is not a result is refused unless
/// --skip-bad-lines.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// JSONL files written by `phpush bench`.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Write the merged lines here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write DIR/report.md, the bar charts and DIR/report.html (as
    /// `bench --report`; the pictures read the scene files the lines name).
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Print the table as JSON.
    #[arg(long)]
    json: bool,
    /// Merge the readable lines of a file that also holds lines that are
    /// not results (or repeat a pair with another result), saying how many
    /// were skipped; without it such a file is refused.
    #[arg(long)]
    skip_bad_lines: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let m = merge(&a.inputs, a.skip_bad_lines)?;
    if !m.missing_shards.is_empty() {
        say!(
            "merge",
            "missing shards: {} (the table covers the others only)",
            m.missing_shards.join(", ")
        );
    }
    if m.duplicates > 0 {
        say!(
            "merge",
            "{} duplicate lines (the same scene, planner and noise) were taken once, from the first file",
            m.duplicates
        );
    }
    if let Some(out) = &a.out {
        let text: String = m.lines.iter().map(|l| l.to_json() + "\n").collect();
        let inputs: Vec<&std::path::Path> = a.inputs.iter().map(|f| f.as_path()).collect();
        phpush::output::apart_from_inputs(out, &inputs, false)?;
        phpush::output::write_file(out, text.as_bytes())?;
    }
    let table = summarise(&m.lines, &m.planners);
    if let Some(dir) = &a.report {
        let c = phpush::bench::calibration(&m.lines, super::CALIBRATION_BINS);
        let scenes = phpush::bench::scenes_of(&m.lines);
        write_report(dir, &table, &m.planners, c.as_ref(), &m.lines, &scenes)?;
    }
    if a.json {
        super::print_json(&table)?;
    } else {
        super::out::print(&table_markdown(&table))?;
        super::print_calibration(&m.lines)?;
    }
    Ok(ExitCode::SUCCESS)
}
