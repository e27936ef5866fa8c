use std::path::PathBuf;
use std::process::ExitCode;

use phpush::Error;
use phpush::export::{ShelfPose, Trajectory, check_rate};
use phpush::plan_file::SavedPlan;
use phpush::scene::load_scene;

/// Writes a plan's whole episode (approach, each push with its retreat,
/// the final reach) as a timed tool-tip trajectory (t, x, y, z, yaw) in the
/// robot's base frame, at the scene's arm speed and push height. See
/// docs/export.md for the frames and for feeding it to a Cartesian planner.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A `phpush solve --json` output.
    plan: PathBuf,
    /// The shelf frame's origin (open edge at the S wall, on the shelf
    /// floor) in the robot's base frame, and the yaw of the shelf's depth
    /// axis from the base's x axis: X,Y,Z in metres, YAW in radians.
    #[arg(long, value_name = "X,Y,Z,YAW", value_parser = parse_pose, allow_hyphen_values = true)]
    shelf_pose: ShelfPose,
    /// Samples per second between waypoints (every waypoint is a sample).
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// csv (a `t,x,y,z,yaw,waypoint` header and one row per sample) or json.
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// The scene file (default: the one the plan names).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output file (default: stdout).
    #[arg(short, long)]
    output: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Format {
    Csv,
    Json,
}

fn parse_pose(s: &str) -> Result<ShelfPose, String> {
    let bad = || format!("'{s}' is not X,Y,Z,YAW (four numbers, for example 1.193,-0.339,0.7,0)");
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z, yaw] if v.iter().all(|c| c.is_finite()) => Ok(ShelfPose { x, y, z, yaw }),
        _ => Err(bad()),
    }
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    check_rate(a.rate)?;
    let plan = SavedPlan::read(&a.plan)?;
    let scene_path = match (&a.scene, &plan.scene) {
        (Some(p), _) => p.clone(),
        (None, Some(p)) => PathBuf::from(p),
        (None, None) => {
            return Err(Error::invalid(
                &a.plan,
                "names no scene; give it with --scene".to_string(),
            ));
        }
    };
    let scene = load_scene(&scene_path)?;
    plan.check_scene(&a.plan, &scene, &scene_path)?;
    let traj = plan
        .trajectory(&scene, a.shelf_pose, a.rate)
        .map_err(|e| Error::invalid(&a.plan, e))?;
    let text = match a.format {
        Format::Csv => csv(&traj),
        Format::Json => serde_json::to_string_pretty(&traj)
            .map_err(|e| Error::Input(format!("could not encode the trajectory: {e}")))?,
    };
    match &a.output {
        Some(path) => {
            phpush::output::apart_from_inputs(path, &[a.plan.as_path()], false)?;
            phpush::output::write_file(path, text.as_bytes())?;
            say!(
                "export",
                "wrote {} ({} samples, {:.3} s)",
                path.display(),
                traj.samples.len(),
                traj.duration_s
            );
        }
        None => super::out::print(&text)?,
    }
    Ok(ExitCode::SUCCESS)
}

fn csv(t: &Trajectory) -> String {
    let mut out = String::from("t,x,y,z,yaw,waypoint\n");
    for s in &t.samples {
        out += &format!(
            "{},{},{},{},{},{}\n",
            s.t, s.x, s.y, s.z, s.yaw, s.waypoint as u8
        );
    }
    out
}
