use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::json;

use phpush::error::Error;
use phpush::plan_file::SavedPlan;
use phpush::render::{PlanPicture, render_scene};
use phpush::scene::load_scene;

/// Draws a scene as SVG: walls and open edge, obstacles and target, the path
/// region, the clusters at r with the closest one's rectangle, the H0
/// persistence diagram, and with --plan each push's sweep (numbered) and the
/// state after it.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene file.
    scene: PathBuf,
    /// A `phpush solve --json` output to draw on the scene.
    #[arg(long)]
    plan: Option<PathBuf>,
    /// Radius of the clusters drawn (m); default min R_{ν,h}, or the whole region.
    #[arg(long)]
    radius: Option<f64>,
    /// Output SVG file.
    #[arg(short, long)]
    output: PathBuf,
    /// Print `{"svg": path, "pushes": n}`.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    if let Some(r) = a.radius.filter(|r| !r.is_finite() || *r <= 0.0) {
        return Err(Error::Input(format!(
            "--radius must be a positive number of metres, got {r}"
        )));
    }
    let mut scene = load_scene(&a.scene)?;
    let plan = match &a.plan {
        Some(path) => {
            let saved = SavedPlan::read(path)?;
            saved.check_scene(path, &mut scene, &a.scene)?;
            Some(PlanPicture::from_saved(&saved))
        }
        None => None,
    };
    let svg = render_scene(&scene, a.radius, plan.as_ref())?;
    let inputs = [a.scene.as_path()].into_iter().chain(a.plan.as_deref());
    phpush::output::apart_from_inputs(&a.output, &inputs.collect::<Vec<_>>(), false)?;
    phpush::output::write_file(&a.output, svg.as_bytes())?;
    say!("render", "wrote {}", a.output.display());
    if a.json {
        let pushes = plan.as_ref().map_or(0, |p| p.pushes.len());
        super::print_json(&json!({ "svg": a.output.display().to_string(), "pushes": pushes }))?;
    }
    Ok(ExitCode::SUCCESS)
}
