//! Model noise: every world draws its own physics, seeded, and every
//! backend builds each job's world with the job's own, so a batch may mix
//! worlds.
use crate::common;

use phpush::scene::load_scene;
use phpush::sim::{Job, Outcome, PhysicsDraw, QuasiStaticSim, Rapier3dSim, RapierSim, Simulator};
use phpush::uncertainty::{MAX_MODEL_NOISE, NoiseSeeds, Stream, Uncertainty};

/// Worlds far from the nominal, both ways.
const WORLDS: [PhysicsDraw; 3] = [
    PhysicsDraw::NOMINAL,
    PhysicsDraw {
        floor_friction: 0.5,
        contact_friction: 1.5,
        disc_mass: 1.5,
        push_height: 0.02,
    },
    PhysicsDraw {
        floor_friction: 1.5,
        contact_friction: 0.5,
        disc_mass: 0.5,
        push_height: -0.02,
    },
];

/// Every `every`-th suite candidate three times, once in each of [`WORLDS`].
fn mixed_jobs(every: usize) -> Vec<Job<'static>> {
    common::suite_jobs()
        .into_iter()
        .step_by(every)
        .flat_map(|j| WORLDS.map(|physics| Job { physics, ..j }))
        .collect()
}

/// A mixed batch gives what each job gives alone, and the worlds differ:
/// some job ends otherwise than its nominal twin.
fn mixed_batch_matches_each_job_alone(sim: &dyn Simulator, every: usize) {
    let jobs = mixed_jobs(every);
    let batch = sim.run(&jobs).unwrap();
    let alone: Vec<Outcome> = jobs
        .iter()
        .map(|j| sim.run(std::slice::from_ref(j)).unwrap().remove(0))
        .collect();
    assert_eq!(batch, alone, "{}", sim.info().adapter);
    let differ = batch
        .chunks(WORLDS.len())
        .filter(|w| w[1..].iter().any(|o| o.end != w[0].end))
        .count();
    println!(
        "{}: {} of {} pushes end otherwise in another world",
        sim.info().adapter,
        differ,
        jobs.len() / WORLDS.len()
    );
    assert!(differ > 0, "the job's physics changed nothing");
}

#[test]
fn rapier2d_builds_each_jobs_world_with_its_physics() {
    mixed_batch_matches_each_job_alone(&RapierSim::default(), 40);
}

#[test]
fn the_kernels_cpu_copy_builds_each_jobs_world_with_its_physics() {
    mixed_batch_matches_each_job_alone(&QuasiStaticSim::default(), 40);
}

#[test]
fn the_3d_evaluator_builds_each_jobs_world_with_its_physics() {
    mixed_batch_matches_each_job_alone(&Rapier3dSim::default(), 160);
}

#[test]
fn the_nominal_draw_is_the_nominal_physics() {
    let p = phpush::sim::PhysicsParams::default();
    assert_eq!(PhysicsDraw::NOMINAL.apply(&p), p);
    assert_eq!(PhysicsDraw::NOMINAL.push_height(0.06, 0.12), 0.06);
    // Kept on the cylinder.
    assert_eq!(WORLDS[1].push_height(0.11, 0.12), 0.12);
}

#[test]
fn model_draws_are_seeded_in_range_and_touch_nothing_without_noise() {
    let s = load_scene("scenes/fig1/fig1.json".as_ref()).unwrap();
    let seeds = NoiseSeeds::new(0, "fig1.json", "phis+");
    let u = Uncertainty::new(0.005, 0.005)
        .unwrap()
        .with_model(0.25)
        .unwrap();
    let draws: Vec<PhysicsDraw> = (0..200)
        .map(|k| u.sample_physics(&s, &mut seeds.rng(Stream::Execution, k)))
        .collect();
    for d in &draws {
        for f in [d.floor_friction, d.contact_friction, d.disc_mass] {
            assert!((0.75..=1.25).contains(&f), "{d:?}");
        }
        assert!(d.push_height.abs() <= 0.25 * s.object_height / 2.0 + 1e-12);
    }
    // The draws spread over the range, and the same seed draws the same.
    let lo = draws.iter().map(|d| d.floor_friction).fold(2.0, f64::min);
    let hi = draws.iter().map(|d| d.floor_friction).fold(0.0, f64::max);
    assert!(lo < 0.8 && hi > 1.2, "{lo} {hi}");
    assert_eq!(
        draws[7],
        u.sample_physics(&s, &mut seeds.rng(Stream::Execution, 7))
    );
    // Without model noise nothing is drawn, so the pose draws after it are
    // those of a run without the field.
    let exact = Uncertainty::new(0.005, 0.005).unwrap();
    let mut a = seeds.rng(Stream::Execution, 3);
    let mut b = seeds.rng(Stream::Execution, 3);
    assert_eq!(exact.sample_physics(&s, &mut a), PhysicsDraw::NOMINAL);
    assert_eq!(
        exact.sample_config(&s, &s.config(), &mut a),
        exact.sample_config(&s, &s.config(), &mut b)
    );
    let none = Uncertainty::default();
    assert!(none.with_model(0.0).unwrap().is_exact());
    assert!(!none.with_model(0.1).unwrap().is_exact());
    for bad in [-0.1, MAX_MODEL_NOISE + 0.01, f64::NAN] {
        assert!(exact.with_model(bad).is_err(), "{bad}");
    }
}

#[cfg(feature = "cli")]
#[test]
fn the_line_records_the_model_noise_and_a_belief_that_differs() {
    let noisy = ["--model-noise", "0.25", "--trials", "2"];
    let run = |extra: &[&str]| common::solve_fig1_rphis(&[&noisy[..], extra].concat());
    let same = run(&[]);
    assert_eq!(same["noise"]["model"], 0.25);
    assert_eq!(same["trials"], 2);
    assert!(same["run"]["settings"].get("belief_model_noise").is_none());
    let apart = run(&["--belief-model-noise", "0.1"]);
    assert_eq!(apart["run"]["settings"]["belief_model_noise"], 0.1);
    assert_ne!(
        same["run"]["fingerprint"], apart["run"]["fingerprint"],
        "the particles' noise changes plans, so it is in the fingerprint"
    );
}

/// A target whose Π(X) a blocker misses by 3 mm (its centre 3 mm outside
/// the band): `phis+` finds the rule met and pushes nothing, but 5 mm of
/// pose noise puts the blocker in Π(X) on some particles, so `rphis`,
/// planning with model noise too, pushes it clear and its trials succeed
/// more often.
#[cfg(feature = "cli")]
#[test]
fn a_blocker_three_millimetres_off_the_path_region_is_pushed_clear_by_rphis() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("three-mm");
    std::fs::create_dir_all(&dir).unwrap();
    let mut s = common::scene([0.45, 0.30], &[[0.25, 0.373], [0.15, 0.18], [0.40, 0.50]]);
    let w = s.corridor_half_width();
    s.obstacles[0][1] = 0.30 + w + 0.003;
    let file = dir.join("three-mm.json");
    std::fs::write(&file, serde_json::to_string(&s).unwrap()).unwrap();
    let noise = [
        "--pose-noise",
        "0.005",
        "--actuation-noise",
        "0.005",
        "--model-noise",
        "0.25",
        "--trials",
        "20",
        "--backend",
        "cpu",
        "--json",
    ];
    let solve = |planner: &str| {
        let mut args = vec!["solve", file.to_str().unwrap(), "--planner", planner];
        args.extend_from_slice(&noise);
        let o = common::phpush(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let failed: u64 = r["trial_failures"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum();
        (r["actions"].as_array().unwrap().len(), 20 - failed)
    };
    let (blind_pushes, blind_ok) = solve("phis+");
    let (robust_pushes, robust_ok) = solve("rphis");
    assert_eq!(blind_pushes, 0, "the rule is met nominally");
    assert!(robust_pushes >= 1, "rphis pushes the blocker clear");
    assert!(
        robust_ok > blind_ok,
        "{robust_ok} against {blind_ok} of 20 trials"
    );
}
