//! Seeded scene generators for the `simple`, `random` and `dense` suites.
//!
//! Scene `i` of `phpush gen --seed S` is made from seed `S + i` alone, so any
//! one scene can be rebuilt from the `seed` it records.

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::region::path_region;
use crate::scene::{Arm, Scene, Shelf, parse_scene};

/// Which family of scenes to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Kind {
    /// 3 obstacles, the target at least w from the walls, at least one blocker.
    Simple,
    /// 8–14 obstacles, the target in the back third behind at least two blockers.
    Random,
    /// 15–25 obstacles, the target in the back third behind at least three
    /// blockers, its corridor at least a cylinder's diameter from both side
    /// walls: every blocker can be swept out of Π(X) to either side, so the
    /// target is never walled in against a wall.
    Dense,
}

impl Kind {
    /// The lowercase name used in file names and `--kind`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Simple => "simple",
            Kind::Random => "random",
            Kind::Dense => "dense",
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
/// Tries at one scene before its parameters are called impossible.
const MAX_ATTEMPTS: usize = 2_000;

/// The generator's knobs. The default is the bundled suites' shelf and
/// radius, with each kind's own obstacle count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenParams {
    /// The shelf's inner size.
    pub shelf: Shelf,
    /// Every cylinder's radius (m).
    pub radius: f64,
    /// Obstacles per scene, drawn uniformly from this inclusive range
    /// (`None`: the kind's own, 3 for simple, 8–14 for random and 15–25 for dense).
    pub obstacles: Option<(usize, usize)>,
}

impl Default for GenParams {
    fn default() -> Self {
        GenParams {
            shelf: SHELF,
            radius: RADIUS,
            obstacles: None,
        }
    }
}

impl GenParams {
    /// Refuses knobs no scene can meet: sizes that are not positive and
    /// finite, a shelf too small for the arm to reach a target past a
    /// blocker, or more obstacles than half the floor holds.
    pub fn check(&self) -> Result<()> {
        let (d, w, r) = (self.shelf.depth, self.shelf.width, self.radius);
        let arm = Arm::default();
        for (name, v) in [("shelf depth", d), ("shelf width", w), ("radius", r)] {
            if !(v.is_finite() && v > 0.0 && v <= 100.0) {
                return Err(Error::Input(format!(
                    "{name} must be a length in metres in (0, 100], got {}",
                    crate::error::readable(v)
                )));
            }
        }
        if w < 2.0 * (arm.radius + r) + 0.01 || d < 8.0 * r {
            return Err(Error::Input(format!(
                "a {d} × {w} m shelf is too small for cylinders of radius {r} m and the \
                 arm: it needs a width of at least {:.3} m and a depth of {:.3} m",
                2.0 * (arm.radius + r) + 0.01,
                8.0 * r
            )));
        }
        if let Some((lo, hi)) = self.obstacles {
            let cap = (0.5 * d * w / (std::f64::consts::PI * (r + SPACING).powi(2))) as usize;
            if lo > hi || hi < 2 || hi > cap {
                return Err(Error::Input(format!(
                    "--obstacles {lo}-{hi}: need 2 ≤ the count (a scene has blockers) and at \
                     most {cap}, the discs that fill half of this shelf's floor"
                )));
            }
        }
        Ok(())
    }
}

/// Generates `count` scenes with seeds `seed..seed + count`.
pub fn generate_suite(kind: Kind, count: usize, seed: u64) -> Vec<Scene> {
    let made = generate_suite_with(kind, count, seed, &GenParams::default());
    made.unwrap_or_default()
}

/// Most scenes one suite holds: far past any benchmark, and a few hundred
/// megabytes of JSON.
pub const MAX_SUITE: usize = 100_000;

/// [`generate_suite`] with other knobs; an error when no scene meets them,
/// or for a count of 0 or past [`MAX_SUITE`].
pub fn generate_suite_with(
    kind: Kind,
    count: usize,
    seed: u64,
    p: &GenParams,
) -> Result<Vec<Scene>> {
    if count == 0 || count > MAX_SUITE {
        return Err(Error::Input(format!(
            "--count must be between 1 and {MAX_SUITE}, got {count}"
        )));
    }
    p.check()?;
    let knobs = knob_flags(p);
    (0..count)
        .map(|i| {
            let mut s = generate_with(kind, seed.wrapping_add(i as u64), p)?;
            s.name = format!("{}-{:03}", kind.name(), i + 1);
            s.generator = Some(format!(
                "phpush gen --kind {} --count {count} --seed {seed}{knobs} (scene {})",
                kind.name(),
                i + 1
            ));
            Ok(s)
        })
        .collect()
}

/// The non-default knobs as `gen` flags, for the scenes' `generator` field.
fn knob_flags(p: &GenParams) -> String {
    let d = GenParams::default();
    let mut out = String::new();
    if p.shelf != d.shelf {
        out += &format!(" --shelf {}x{}", p.shelf.depth, p.shelf.width);
    }
    if p.radius != d.radius {
        out += &format!(" --radius {}", p.radius);
    }
    if let Some((lo, hi)) = p.obstacles {
        out += &format!(" --obstacles {lo}-{hi}");
    }
    out
}

/// One scene of `kind` from `seed`; retries internally until it is valid.
pub fn generate(kind: Kind, seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        if let Some(scene) = attempt(kind, seed, &GenParams::default(), &mut rng) {
            return scene;
        }
    }
}

/// One scene of `kind` from `seed` with knobs `p`; an error when
/// 2,000 tries find none.
pub fn generate_with(kind: Kind, seed: u64, p: &GenParams) -> Result<Scene> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..MAX_ATTEMPTS)
        .find_map(|_| attempt(kind, seed, p, &mut rng))
        .ok_or_else(|| {
            Error::Input(format!(
                "no {} scene with these knobs after {MAX_ATTEMPTS} tries (seed {seed}): \
                 fewer or smaller obstacles, or a larger shelf",
                kind.name()
            ))
        })
}

fn attempt(kind: Kind, seed: u64, p: &GenParams, rng: &mut ChaCha8Rng) -> Option<Scene> {
    let r = p.radius;
    let w = Arm::default().radius + r;
    let (d, width) = (p.shelf.depth, p.shelf.width);
    let pick = |rng: &mut ChaCha8Rng, default: (usize, usize)| {
        let (lo, hi) = p.obstacles.unwrap_or(default);
        if lo == hi {
            lo
        } else {
            rng.random_range(lo..=hi)
        }
    };
    let (target, count, blockers) = match kind {
        Kind::Simple => {
            let t = DVec2::new(
                rng.random_range(0.35f64.min(d - r - 0.03)..d - r - 0.02),
                rng.random_range(w + 0.005..width - w - 0.005),
            );
            (t, pick(rng, (3, 3)), 1)
        }
        Kind::Random => {
            let t = DVec2::new(
                rng.random_range(2.0 * d / 3.0..d - r),
                rng.random_range(r..width - r),
            );
            (t, pick(rng, (8, 14)), 2)
        }
        Kind::Dense => {
            let side = w + 2.0 * r + SPACING;
            if width < 2.0 * side + 0.01 {
                return None;
            }
            let t = DVec2::new(
                rng.random_range(2.0 * d / 3.0..d - r),
                rng.random_range(side..width - side),
            );
            (t, pick(rng, (15, 25)), 3)
        }
    };
    let target = round(target);
    let mut scene = Scene {
        name: String::new(),
        source: "phpush generator".into(),
        units: "m".into(),
        shelf: p.shelf,
        object_radius: r,
        object_height: 0.1,
        target: target.into(),
        obstacles: Vec::new(),
        arm: Arm::default(),
        seed: Some(seed),
        generator: None,
        removed: Vec::new(),
    };
    let mut placed = vec![target];
    // Blockers first, sampled in the corridor in front of the target.
    let mut tries = 0;
    while scene.obstacles.len() < count && tries < 20_000 {
        tries += 1;
        let p = if scene.obstacles.len() < blockers {
            let region = path_region(&scene, &scene.config());
            let local = DVec2::new(
                rng.random_range(region.band.min.x + r..region.band.max.x),
                rng.random_range(region.band.min.y..region.band.max.y),
            );
            region.frame.to_world(local)
        } else {
            DVec2::new(rng.random_range(r..d - r), rng.random_range(r..width - r))
        };
        let p = round(p);
        let inside = p.x >= r && p.x <= d - r && p.y >= r && p.y <= width - r;
        if inside && placed.iter().all(|q| q.distance(p) >= 2.0 * r + SPACING) {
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
