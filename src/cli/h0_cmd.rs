use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use phpush::points::read_points_csv;
use phpush::topology::h0_bars;

/// Prints the H0 bars `[birth, death]` (Ripser's convention: Euclidean edge
/// lengths, zero-length bars dropped, one infinite bar).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// CSV file of `x,y` rows (an optional `x,y` header, `#` comments allowed).
    points: PathBuf,
    /// Print `{"bars": [[birth, death], ...]}` with `null` for the infinite death.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let points = read_points_csv(&a.points)?;
    let bars = h0_bars(&points);
    if a.json {
        let bars: Vec<_> = bars
            .iter()
            .map(|b| json!([b.birth, b.death.is_finite().then_some(b.death)]))
            .collect();
        super::print_json(&json!({ "bars": bars }))?;
    } else {
        super::out::line(format_args!("{} points, {} bars", points.len(), bars.len()))?;
        for b in &bars {
            super::out::line(format_args!(
                "[{}, {})",
                phpush::error::readable(b.birth),
                phpush::error::readable(b.death)
            ))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
