//! Plan a bundled scene from Rust, execute the plan in 3D, and print what
//! happened: `cargo run --release --example plan_from_rust [SCENE]`.
use phpush::execute::{ExecuteParams, execute};
use phpush::planner::{PlanSettings, planner_by_name};
use phpush::scene::load_scene;
use phpush::sim::{Rapier3dSim, RapierSim};

fn main() -> Result<(), phpush::Error> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenes/fig1/fig1.json".into());
    let scene = load_scene(path.as_ref())?;
    // Plan on rapier2d, the CPU backend, with the default budgets.
    let plan =
        planner_by_name("phis+")?.plan(&scene, &RapierSim::default(), &PlanSettings::default())?;
    println!(
        "{}: {:?} after {} nodes",
        scene.name, plan.status, plan.nodes_expanded
    );
    for (i, a) in plan.actions.iter().enumerate() {
        println!(
            "  push {}: {:?} {:?} of obstacles {:?}",
            i + 1,
            a.primitive,
            a.direction,
            a.objects
        );
    }
    // Judge it on the reference physics, as `phpush solve` does.
    let run = execute(
        &scene,
        &plan.actions,
        &Rapier3dSim::default(),
        &ExecuteParams::default(),
    );
    println!(
        "executed in 3D: {} ({:.1} s of arm time)",
        run.failure.map_or("success", |f| f.as_str()),
        run.execution_time
    );
    Ok(())
}
