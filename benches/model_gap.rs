//! How far the planners' 2D physics (rapier2d) is from the 3D evaluator that
//! judges their plans, push by push: every root candidate push of the
//! improved set on each bundled folder, replayed from the same start in
//! both, and compared on what the planner relies on (which obstacles are
//! left in Π(X), and where the cylinders end).
//!
//! Cylinders are split by how they moved: *carried* ones lie in the band
//! the arm's capsule sweeps at the start, *chained* ones were pushed only
//! by other cylinders. `cargo bench --bench model_gap`; `GAP_MODEL=kernel`
//! compares the GPU kernel's model (its CPU copy) instead of rapier2d.
use glam::DVec2;
use rayon::prelude::*;

use phpush::planner::{Candidate, root_candidates};
use phpush::region::path_region;
use phpush::scene::{Scene, load_scene, scene_files};
use phpush::sim::{Evaluator, Outcome, PhysicsParams, QuasiStaticSim, Rapier3dSim, RapierSim};
use phpush::uncertainty::PUSHED;
use phpush::walls::{arm_segment, point_segment_distance};

/// Spacing of the arm poses that sample its swept band (m).
const BAND_STEP: f64 = 0.005;

/// One candidate push in both models.
struct Pair {
    far: bool,
    flagged_2d: bool,
    flagged_3d: bool,
    same_region: bool,
    carried: Vec<f64>,
    chained: Vec<f64>,
}

fn main() {
    println!(
        "| folder | pushes | 2D jams | 3D stalls, jams, topples or falls | flags agree | flagged in 2D only, in 3D only | same Π(X) obstacles after (unflagged pushes) | carried: median, p90 difference (mm) | chained: median, p90 difference (mm) | chained cylinders | a cylinder 1 cm apart |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for folder in ["scenes/papallas", "scenes/random", "scenes/dense"] {
        let scenes: Vec<Scene> = scene_files(&[folder.into()])
            .expect("a bundled folder")
            .iter()
            .map(|f| load_scene(f).expect("a bundled scene"))
            .collect();
        let pairs: Vec<Pair> = root_candidates(&scenes).par_iter().map(compare).collect();
        report(folder, &pairs);
    }
}

fn compare(c: &Candidate) -> Pair {
    let job = c.job();
    let two = if std::env::var("GAP_MODEL").is_ok_and(|m| m == "kernel") {
        QuasiStaticSim {
            params: params_2d(),
        }
        .rollout(&job)
    } else {
        RapierSim::new(params_2d()).replay(&job)
    };
    let three = Rapier3dSim::default().replay(&job);
    let band = arm_band(c);
    let (mut carried, mut chained) = (Vec::new(), Vec::new());
    for (i, &start) in c.start.obstacles.iter().enumerate() {
        let (a, b) = (two.end.obstacles[i], three.end.obstacles[i]);
        if a.distance(start) <= PUSHED && b.distance(start) <= PUSHED {
            continue;
        }
        let gap = a.distance(b) * 1000.0;
        if band(start) {
            carried.push(gap)
        } else {
            chained.push(gap)
        }
    }
    Pair {
        far: carried.iter().chain(&chained).any(|&g| g > 10.0),
        flagged_2d: two.jammed,
        flagged_3d: flagged(&three),
        same_region: blockers(c.scene, &two) == blockers(c.scene, &three),
        carried,
        chained,
    }
}

/// The 2D model's constants, with `GAP_CONTACT_FRICTION`,
/// `GAP_FLOOR_FRICTION`, `GAP_SPIN_FRICTION` and `GAP_DISC_SPIN` overriding the defaults,
/// and for the kernel `GAP_MAX_STEP`, `GAP_ITERATIONS`, `GAP_JAM_DEPTH` and
/// `GAP_LEAD_LOAD`: the
/// bench is how a change to them is judged against the 3D evaluator.
fn params_2d() -> PhysicsParams {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let mut p = PhysicsParams::default();
    if let Some(v) = var("GAP_CONTACT_FRICTION") {
        p.contact_friction = v;
    }
    if let Some(v) = var("GAP_FLOOR_FRICTION") {
        p.floor_friction = v;
    }
    if let Some(v) = var("GAP_SPIN_FRICTION") {
        p.spin_friction = v;
    }
    if let Some(v) = var("GAP_MAX_STEP") {
        p.max_step = v;
    }
    if let Some(v) = std::env::var("GAP_ITERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        p.iterations = v;
    }
    if let Some(v) = var("GAP_JAM_DEPTH") {
        p.jam_depth = v;
    }
    if let Some(v) = var("GAP_LEAD_LOAD") {
        p.lead_load = v;
    }
    if let Ok(v) = std::env::var("GAP_DISC_SPIN") {
        p.disc_spin = v != "0";
    }
    p
}

fn flagged(o: &Outcome) -> bool {
    o.stalled || o.jammed || o.toppled || o.fell
}

fn blockers(scene: &Scene, o: &Outcome) -> Vec<usize> {
    path_region(scene, &o.end).obstacles
}

/// Whether a cylinder centred at a point touches the arm's capsule at some
/// pose along the push.
fn arm_band<'a>(c: &'a Candidate) -> impl Fn(DVec2) -> bool + 'a {
    let s = c.scene;
    let reach = s.object_radius + s.arm.radius;
    let mut poses = Vec::new();
    for w in c.action.waypoints.windows(2) {
        let n = (w[0].distance(w[1]) / BAND_STEP).ceil().max(1.0) as usize;
        poses.extend((0..=n).map(|k| {
            let tip = w[0].lerp(w[1], k as f64 / n as f64);
            arm_segment(s, tip, c.action.heading)
        }));
    }
    move |p| {
        poses
            .iter()
            .any(|&(a, b)| point_segment_distance(p, a, b) <= reach)
    }
}

fn report(folder: &str, pairs: &[Pair]) {
    let unflagged: Vec<&Pair> = pairs
        .iter()
        .filter(|p| !p.flagged_2d && !p.flagged_3d)
        .collect();
    let same = unflagged.iter().filter(|p| p.same_region).count();
    let gaps = |f: fn(&Pair) -> &Vec<f64>| {
        let mut v: Vec<f64> = unflagged
            .iter()
            .flat_map(|p| f(p).iter().copied())
            .collect();
        v.sort_by(f64::total_cmp);
        let q = |x: f64| {
            v.get(((v.len() as f64 - 1.0) * x).round() as usize)
                .copied()
                .unwrap_or(0.0)
        };
        (q(0.5), q(0.9), v.len())
    };
    let (c50, c90, _) = gaps(|p| &p.carried);
    let (h50, h90, hn) = gaps(|p| &p.chained);
    println!(
        "| {} | {} | {} | {} | {:.1}% | {}, {} | {:.1}% of {} | {:.1}, {:.1} | {:.1}, {:.1} | {} | {:.1}% |",
        folder.trim_start_matches("scenes/"),
        pairs.len(),
        pairs.iter().filter(|p| p.flagged_2d).count(),
        pairs.iter().filter(|p| p.flagged_3d).count(),
        100.0
            * pairs
                .iter()
                .filter(|p| p.flagged_2d == p.flagged_3d)
                .count() as f64
            / pairs.len().max(1) as f64,
        pairs
            .iter()
            .filter(|p| p.flagged_2d && !p.flagged_3d)
            .count(),
        pairs
            .iter()
            .filter(|p| !p.flagged_2d && p.flagged_3d)
            .count(),
        100.0 * same as f64 / unflagged.len().max(1) as f64,
        unflagged.len(),
        c50,
        c90,
        h50,
        h90,
        hn,
        100.0 * unflagged.iter().filter(|p| p.far).count() as f64 / unflagged.len().max(1) as f64
    );
}
