use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::{Value, json};

use phpush::analysis::{Analysis, TopologyParams};
use phpush::push::Push;
use phpush::scene::{load_scene, scene_files};

/// Shows which cylinders block the target, their H0 diagram, R_ν and R_{ν,h},
/// and the exact sweep for every candidate radius.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene files or directories (searched recursively for `*.json`).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Persistence margin ν (m).
    #[arg(long, default_value_t = TopologyParams::default().nu)]
    nu: f64,
    /// Print JSON: one object for one scene, an array for several.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    if !(a.nu.is_finite() && a.nu >= 0.0 && a.nu <= 1.0) {
        return Err(phpush::Error::Input(format!(
            "--nu must be a length in metres between 0 and 1, got {}",
            a.nu
        )));
    }
    let params = TopologyParams { nu: a.nu };
    let files = scene_files(&a.scenes)?;
    let mut docs = Vec::new();
    for file in &files {
        let scene = load_scene(file)?;
        let config = scene.config();
        let analysis = Analysis::new(&scene, &config, &params);
        let pushes = analysis.pushes(&scene, &config);
        if a.json {
            docs.push(to_json(file, &analysis, &pushes));
        } else {
            print_summary(file, &analysis, &pushes);
        }
    }
    if a.json {
        let single = files.len() == 1 && a.scenes.len() == 1 && a.scenes[0].is_file();
        super::print_json(&if single {
            docs.remove(0)
        } else {
            Value::Array(docs)
        });
    }
    Ok(ExitCode::SUCCESS)
}

fn to_json(file: &std::path::Path, an: &Analysis, pushes: &[Push]) -> Value {
    json!({
        "scene": file.display().to_string(),
        "path_region": {
            "angle": an.region.angle(),
            "tilt": an.region.tilt,
            "obstacles": an.region.obstacles,
            "polygon": an.region.polygon().map(|p| [p.x, p.y]),
        },
        "h0_deaths": an.deaths,
        "persistent_radii": an.persistent,
        "candidate_radii": an.candidates,
        "pushes": pushes.iter().map(push_json).collect::<Vec<_>>(),
    })
}

/// The JSON of one candidate push.
fn push_json(p: &Push) -> Value {
    json!({
        "radius": p.radius,
        "objects": p.objects,
        "rect": p.rect.to_array(),
        "direction": p.direction,
        "waypoints": p.waypoints.iter().map(|w| [w.x, w.y]).collect::<Vec<_>>(),
    })
}

fn print_summary(file: &std::path::Path, an: &Analysis, pushes: &[Push]) {
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "{}: {} blockers {:?} ({:?}, φ = {:.3} rad)",
        file.display(),
        an.region.obstacles.len(),
        an.region.obstacles,
        an.region.tilt,
        an.region.angle()
    );
    println!("  H0 deaths:       [{}]", fmt(&an.deaths));
    println!("  R_ν:             [{}]", fmt(&an.persistent));
    println!("  R_ν,h:           [{}]", fmt(&an.candidates));
    for p in pushes {
        let r = p
            .radius
            .map_or("whole region".to_string(), |r| format!("r = {r:.4}"));
        println!(
            "  push {r}: objects {:?}, {:?}, {} waypoints",
            p.objects,
            p.direction,
            p.waypoints.len()
        );
    }
}
