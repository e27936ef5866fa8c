use std::path::PathBuf;
use std::process::ExitCode;

use phpush::Error;
use std::io::Write;

use phpush::export::{Sample, ShelfPose, check_pose, check_rate, episode_size, samples};
use phpush::plan_file::SavedPlan;
use phpush::scene::load_scene;
use serde::Serialize;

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
    /// csv (a `t,x,y,z,yaw,waypoint,tool` header and one row per sample) or json.
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// The scene file (default: the one the plan names).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output file (default: stdout).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Export a plan that failed when it was executed (refused without it).
    #[arg(long)]
    allow_failed: bool,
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
    let mut scene = load_scene(&scene_path)?;
    plan.check_scene(&a.plan, &mut scene, &scene_path)?;
    check_pose(&a.shelf_pose)?;
    let bad_plan = |e: String| Error::invalid(&a.plan, e);
    let legs = plan.legs(&scene, a.allow_failed).map_err(bad_plan)?;
    let (duration, count) =
        episode_size(&scene, &legs, a.rate).map_err(|e| bad_plan(e.to_string()))?;
    let header = Header {
        shelf_pose: a.shelf_pose,
        speed: scene.arm.speed,
        rate_hz: a.rate,
        duration_s: duration,
    };
    let samples = || samples(&scene, &legs, a.shelf_pose, a.rate);
    let fill = |w: &mut dyn Write| match a.format {
        Format::Csv => write_csv(w, samples()),
        Format::Json => write_json(w, &header, samples()),
    };
    match &a.output {
        Some(path) => {
            phpush::output::apart_from_inputs(path, &[a.plan.as_path()], false)?;
            phpush::output::write_with(path, fill)?;
            say!(
                "export",
                "wrote {} ({count} samples, {duration:.3} s)",
                path.display()
            );
        }
        None => super::out::stream(fill)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// The trajectory's fields before its samples, as the JSON document has them.
#[derive(Serialize)]
struct Header {
    shelf_pose: ShelfPose,
    speed: f64,
    rate_hz: f64,
    duration_s: f64,
}

fn write_csv(w: &mut dyn Write, samples: impl Iterator<Item = Sample>) -> std::io::Result<()> {
    writeln!(w, "t,x,y,z,yaw,waypoint,tool")?;
    for s in samples {
        writeln!(
            w,
            "{},{},{},{},{},{},{}",
            s.t,
            s.x,
            s.y,
            s.z,
            s.yaw,
            s.waypoint as u8,
            s.tool.map_or("", |e| e.as_str())
        )?;
    }
    Ok(())
}

/// `{"shelf_pose": …, …, "samples": [ … ]}`, one sample a line, written as
/// the samples come.
fn write_json(
    w: &mut dyn Write,
    header: &Header,
    samples: impl Iterator<Item = Sample>,
) -> std::io::Result<()> {
    let head = serde_json::to_string_pretty(header)?;
    // The header object without its closing brace, then the samples.
    let open = head.trim_end().trim_end_matches('}').trim_end();
    write!(w, "{open},\n  \"samples\": [")?;
    for (k, s) in samples.enumerate() {
        let sep = if k == 0 { "\n    " } else { ",\n    " };
        write!(w, "{sep}{}", serde_json::to_string(&s)?)?;
    }
    writeln!(w, "\n  ]\n}}")
}
