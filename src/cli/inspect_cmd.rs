use std::path::PathBuf;
use std::process::ExitCode;

use phpush::analysis::{Inspection, TopologyParams};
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
    /// The tool the picks are tried with, over each scene's `arm.tool`.
    #[arg(long, value_enum)]
    tool: Option<phpush::scene::Tool>,
    /// Print JSON: one object for one scene, an array for several.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    if !(a.nu.is_finite() && a.nu >= 0.0 && a.nu <= 1.0) {
        return Err(phpush::Error::Input(format!(
            "--nu must be a length in metres between 0 and 1, got {}",
            phpush::error::readable(a.nu)
        )));
    }
    let params = TopologyParams { nu: a.nu };
    let files = scene_files(&a.scenes)?;
    let mut docs = Vec::new();
    for file in &files {
        let mut scene = load_scene(file)?;
        if let Some(t) = a.tool {
            scene.arm.tool = t;
        }
        let inspection = Inspection::new(&file.display().to_string(), &scene, &params);
        if a.json {
            docs.push(inspection);
        } else {
            print_summary(&inspection)?;
        }
    }
    if a.json {
        let single = files.len() == 1 && a.scenes.len() == 1 && a.scenes[0].is_file();
        if single {
            super::print_json(&docs[0])?;
        } else {
            super::print_json(&docs)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_summary(an: &Inspection) -> phpush::Result<()> {
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    super::out::line(format_args!(
        "{}: {} blockers {:?} ({:?}, φ = {:.3} rad)",
        an.scene,
        an.path_region.obstacles.len(),
        an.path_region.obstacles,
        an.path_region.tilt,
        an.path_region.angle
    ))?;
    super::out::line(format_args!("  H0 deaths:       [{}]", fmt(&an.h0_deaths)))?;
    super::out::line(format_args!(
        "  R_ν:             [{}]",
        fmt(&an.persistent_radii)
    ))?;
    super::out::line(format_args!(
        "  R_ν,h:           [{}]",
        fmt(&an.candidate_radii)
    ))?;
    for p in &an.pushes {
        let r = p
            .radius
            .map_or("whole region".to_string(), |r| format!("r = {r:.4}"));
        super::out::line(format_args!(
            "  push {r}: objects {:?}, {:?}, {} waypoints",
            p.objects,
            p.direction,
            p.waypoints.len()
        ))?;
    }
    for p in &an.picks {
        let how = match (&p.refused, p.lane_deg) {
            (Some(why), _) if p.in_the_lane.is_empty() => why.clone(),
            (Some(why), _) => format!("{why}; in its straight lane: {:?}", p.in_the_lane),
            (None, Some(deg)) => format!("on a lane {deg:+.0}° off straight in"),
            (None, None) => String::new(),
        };
        super::out::line(format_args!(
            "  pick {} with the {}: {how}",
            p.object,
            p.tool.as_str()
        ))?;
    }
    Ok(())
}
