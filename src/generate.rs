//! Seeded scene generators for the `simple` and `random` suites.
//!
//! Scene `i` of `phpush gen --seed S` is made from seed `S + i` alone, so any
//! one scene can be rebuilt from the `seed` it records.

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::region::path_region;
use crate::scene::{Arm, Scene, Shelf, parse_scene};

/// Which family of scenes to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// 3 obstacles, the target at least w from the walls, at least one blocker.
    Simple,
    /// 8–14 obstacles, the target in the back third behind at least two blockers.
    Random,
}

impl Kind {
    /// The lowercase name used in file names and `--kind`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Simple => "simple",
            Kind::Random => "random",
        }
    }
}

/// The shelf of the Papallas scenes, so every suite shares one robot and shelf.
const SHELF: Shelf = Shelf {
    depth: 0.594,
    width: 0.584,
};
const RADIUS: f64 = 0.03;
/// Extra gap between generated discs, so rounding to 0.01 mm never overlaps them.
const SPACING: f64 = 0.002;

/// Generates `count` scenes with seeds `seed..seed + count`.
pub fn generate_suite(kind: Kind, count: usize, seed: u64) -> Vec<Scene> {
    (0..count)
        .map(|i| {
            let mut s = generate(kind, seed.wrapping_add(i as u64));
            s.name = format!("{}-{:03}", kind.name(), i + 1);
            s.generator = Some(format!(
                "phpush gen --kind {} --count {count} --seed {seed} (scene {})",
                kind.name(),
                i + 1
            ));
            s
        })
        .collect()
}

/// One scene of `kind` from `seed`; retries internally until it is valid.
pub fn generate(kind: Kind, seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        if let Some(scene) = attempt(kind, seed, &mut rng) {
            return scene;
        }
    }
}

fn attempt(kind: Kind, seed: u64, rng: &mut ChaCha8Rng) -> Option<Scene> {
    let w = Arm::default().radius + RADIUS;
    let (d, width) = (SHELF.depth, SHELF.width);
    let (target, count, blockers) = match kind {
        Kind::Simple => {
            let t = DVec2::new(
                rng.random_range(0.35..d - RADIUS - 0.02),
                rng.random_range(w + 0.005..width - w - 0.005),
            );
            (t, 3, 1)
        }
        Kind::Random => {
            let t = DVec2::new(
                rng.random_range(2.0 * d / 3.0..d - RADIUS),
                rng.random_range(RADIUS..width - RADIUS),
            );
            (t, rng.random_range(8..=14), 2)
        }
    };
    let target = round(target);
    let mut scene = Scene {
        name: String::new(),
        source: "phpush generator".into(),
        units: "m".into(),
        shelf: SHELF,
        object_radius: RADIUS,
        object_height: 0.1,
        target: target.into(),
        obstacles: Vec::new(),
        arm: Arm::default(),
        seed: Some(seed),
        generator: None,
    };
    let mut placed = vec![target];
    // Blockers first, sampled in the corridor in front of the target.
    let mut tries = 0;
    while scene.obstacles.len() < count && tries < 20_000 {
        tries += 1;
        let p = if scene.obstacles.len() < blockers {
            let region = path_region(&scene, &scene.config());
            let local = DVec2::new(
                rng.random_range(region.band.min.x + RADIUS..region.band.max.x),
                rng.random_range(region.band.min.y..region.band.max.y),
            );
            region.frame.to_world(local)
        } else {
            DVec2::new(
                rng.random_range(RADIUS..d - RADIUS),
                rng.random_range(RADIUS..width - RADIUS),
            )
        };
        let p = round(p);
        let inside = p.x >= RADIUS && p.x <= d - RADIUS && p.y >= RADIUS && p.y <= width - RADIUS;
        if inside
            && placed
                .iter()
                .all(|q| q.distance(p) >= 2.0 * RADIUS + SPACING)
        {
            placed.push(p);
            scene.obstacles.push(p.into());
        }
    }
    let region = path_region(&scene, &scene.config());
    let ok = scene.obstacles.len() == count && region.obstacles.len() >= blockers;
    // Round-trip through the loader so every generated scene passes validation.
    let text = serde_json::to_vec(&scene).ok()?;
    (ok && parse_scene(&text, "generated".as_ref()).is_ok()).then_some(scene)
}

fn round(p: DVec2) -> DVec2 {
    (p * 1e5).round() / 1e5
}
