use phpush::execute::{ExecuteParams, execute};
use phpush::planner::{PlanSettings, planner_by_name};
use phpush::scene::{load_scene, scene_files};
use phpush::sim::{PhysicsParams, QuasiStaticSim, RapierSim};
fn main() {
    let mut scenes: Vec<_> = scene_files(&["scenes/papallas".into()]).unwrap().iter().map(|f| load_scene(f).unwrap()).collect();
    scenes.extend(scene_files(&["scenes/random".into()]).unwrap().iter().take(40).map(|f| load_scene(f).unwrap()));
    let rapier = RapierSim::default();
    for mu in [0.3] {
        let qs = QuasiStaticSim { params: PhysicsParams { contact_friction: mu, ..Default::default() } };
        for name in ["phis", "phis+"] {
            let p = planner_by_name(name).unwrap();
            let ok: Vec<bool> = scenes.iter().map(|s| {
                let plan = p.plan(s, &qs, &PlanSettings::default()).unwrap();
                execute(s, &plan.actions, &rapier, &ExecuteParams::default()).success
            }).collect();
            println!("mu {mu} {name}: papallas {}/10, random {}/40", ok[..10].iter().filter(|x| **x).count(), ok[10..].iter().filter(|x| **x).count());
        }
    }
}
