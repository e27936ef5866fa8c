//! The uncertainty model (docs/design.md, "Uncertainty"), shared by execution
//! trials, closed-loop observation and the robust planners' particles.
//!
//! The planner sees the nominal poses; the world is nominal + pose noise,
//! every in-shelf arm waypoint is off by actuation noise, and under model
//! noise each world draws its own physics ([`PhysicsDraw`]). Every draw comes
//! from a seed made by [`NoiseSeeds`], so a shard, a resume or another
//! thread count draws the same noise.

use glam::DVec2;
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::error::{Error, Result};
use crate::scene::{Config, Scene};
use crate::sim::PhysicsDraw;

/// Draws of a disc that overlaps a wall or another disc before it is left at
/// its nominal pose.
pub const MAX_REDRAWS: usize = 100;
/// Largest accepted standard deviation (m): far beyond any camera or arm,
/// and it keeps perturbed waypoints near the shelf, so a path stays short.
pub const MAX_SIGMA: f64 = 0.1;
/// Largest accepted model noise F: masses and frictions then range over
/// ×[0.5, 1.5], and the push height over the middle half of the cylinder.
pub const MAX_MODEL_NOISE: f64 = 0.5;
/// Discs closer than 2r by more than this overlap (as in scene validation).
const OVERLAP_TOL: f64 = 1e-6;

/// Pose and actuation noise, as standard deviations of x and y (m), and
/// model noise, as a relative spread of the physics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Uncertainty {
    /// σ_p: every cylinder's x and y, target included.
    pub pose: f64,
    /// σ_a: every arm waypoint inside the shelf (x > 0).
    pub actuation: f64,
    /// F: each world's floor friction, contact friction and cylinder mass
    /// are the nominal times a uniform draw in [1 − F, 1 + F], and its push
    /// height the nominal ± a uniform draw up to F·H/2 (docs/physics.md,
    /// "Noise").
    pub model: f64,
}

impl Uncertainty {
    /// A model with both deviations checked: finite, ≥ 0 and ≤ [`MAX_SIGMA`].
    pub fn new(pose: f64, actuation: f64) -> Result<Self> {
        for (name, v) in [("pose noise", pose), ("actuation noise", actuation)] {
            if !(v.is_finite() && (0.0..=MAX_SIGMA).contains(&v)) {
                return Err(Error::Input(format!(
                    "{name} must be a standard deviation in metres between 0 and {MAX_SIGMA}, got {}",
                    crate::error::readable(v)
                )));
            }
        }
        Ok(Uncertainty {
            pose,
            actuation,
            model: 0.0,
        })
    }

    /// This model with model noise `f`, checked: finite, ≥ 0 and ≤
    /// [`MAX_MODEL_NOISE`].
    pub fn with_model(self, f: f64) -> Result<Self> {
        if !(f.is_finite() && (0.0..=MAX_MODEL_NOISE).contains(&f)) {
            return Err(Error::Input(format!(
                "model noise must be a relative spread between 0 and {MAX_MODEL_NOISE}, got {}",
                crate::error::readable(f)
            )));
        }
        Ok(Uncertainty { model: f, ..self })
    }

    /// Every noise is zero: every draw is the nominal.
    pub fn is_exact(&self) -> bool {
        self.pose == 0.0 && self.actuation == 0.0 && self.model == 0.0
    }

    /// One world's physics for `scene`: nominal without model noise (and
    /// then `rng` is not touched, so the other draws stay as they were).
    pub fn sample_physics(&self, scene: &Scene, rng: &mut ChaCha8Rng) -> PhysicsDraw {
        let f = self.model;
        if f == 0.0 {
            return PhysicsDraw::NOMINAL;
        }
        let mut factor = || 1.0 + rng.random_range(-f..=f);
        PhysicsDraw {
            floor_friction: factor(),
            contact_friction: factor(),
            disc_mass: factor(),
            push_height: (factor() - 1.0) * scene.object_height / 2.0,
        }
    }

    /// A physical draw of the world around `nominal`: each disc, in scene
    /// order (target first), is drawn until it overlaps neither a wall nor
    /// another disc, at most [`MAX_REDRAWS`] times, else left at its nominal
    /// pose. Checking each draw against the others' current poses keeps the
    /// result free of overlaps whenever `nominal` is.
    pub fn sample_config(&self, scene: &Scene, nominal: &Config, rng: &mut ChaCha8Rng) -> Config {
        let mut c = nominal.clone();
        let Some(normal) = normal(self.pose) else {
            return c;
        };
        for i in 0..c.obstacles.len() + 1 {
            if on_shelf(&c, i) {
                redraw(scene, &mut c, i, &normal, rng);
            }
        }
        c
    }

    /// A world drawn around `nominal`: its poses ([`Uncertainty::sample_config`]),
    /// then its physics ([`Uncertainty::sample_physics`]).
    pub fn sample_world(
        &self,
        scene: &Scene,
        nominal: &Config,
        rng: &mut ChaCha8Rng,
    ) -> (Config, PhysicsDraw) {
        let c = self.sample_config(scene, nominal, rng);
        (c, self.sample_physics(scene, rng))
    }

    /// `path` with actuation noise on every waypoint inside the shelf.
    pub fn sample_path(&self, path: &[DVec2], rng: &mut ChaCha8Rng) -> Vec<DVec2> {
        let mut out = path.to_vec();
        if let Some(normal) = normal(self.actuation) {
            for w in out.iter_mut().filter(|w| w.x > 0.0) {
                *w += DVec2::new(normal.sample(rng), normal.sample(rng));
            }
        }
        out
    }
}

/// A cylinder that moved less than this in a push is taken as not pushed
/// by it, and carries no model error (m).
pub const PUSHED: f64 = 0.003;

/// The error a 2D model makes on a push: every obstacle that moved more
/// than [`PUSHED`] from `before` to `after` is displaced by σ = `sigma` on
/// x and y, redrawn where it would overlap a disc or a wall (left where the
/// model put it if no draw fits).
pub fn model_error(
    scene: &Scene,
    before: &Config,
    after: &mut Config,
    sigma: f64,
    rng: &mut ChaCha8Rng,
) {
    let Some(normal) = normal(sigma) else {
        return;
    };
    for i in 1..after.obstacles.len() + 1 {
        if on_shelf(after, i) && disc(after, i).distance(disc(before, i)) > PUSHED {
            redraw(scene, after, i, &normal, rng);
        }
    }
}

/// Moves disc `i` of `c` by a draw of `normal` on x and y, drawn again
/// while it would overlap a wall or another disc, at most [`MAX_REDRAWS`]
/// times, else left where it is.
fn redraw(scene: &Scene, c: &mut Config, i: usize, normal: &Normal<f64>, rng: &mut ChaCha8Rng) {
    let home = disc(c, i);
    for _ in 0..MAX_REDRAWS {
        let p = home + DVec2::new(normal.sample(rng), normal.sample(rng));
        if fits(scene, c, i, p) {
            *disc_mut(c, i) = p;
            return;
        }
    }
}

fn normal(sigma: f64) -> Option<Normal<f64>> {
    (sigma > 0.0)
        .then(|| Normal::new(0.0, sigma).ok())
        .flatten()
}

/// Whether disc `i` ([`disc`]'s numbering) is on the shelf: not picked off.
fn on_shelf(c: &Config, i: usize) -> bool {
    i == 0 || c.is_present(i - 1)
}

/// Disc `i` of a configuration: 0 is the target, `k + 1` obstacle `k`.
fn disc(c: &Config, i: usize) -> DVec2 {
    if i == 0 { c.target } else { c.obstacles[i - 1] }
}

fn disc_mut(c: &mut Config, i: usize) -> &mut DVec2 {
    if i == 0 {
        &mut c.target
    } else {
        &mut c.obstacles[i - 1]
    }
}

/// Disc `i` at `p` lies on the shelf, inside its walls, clear of every other disc.
fn fits(scene: &Scene, c: &Config, i: usize, p: DVec2) -> bool {
    let r = scene.object_radius;
    let (d, w) = (scene.shelf.depth, scene.shelf.width);
    let inside = p.x >= r - OVERLAP_TOL
        && p.x <= d - r + OVERLAP_TOL
        && p.y >= r - OVERLAP_TOL
        && p.y <= w - r + OVERLAP_TOL;
    let min_d2 = (2.0 * r - OVERLAP_TOL).powi(2);
    inside
        && (0..c.obstacles.len() + 1)
            .filter(|&j| j != i && on_shelf(c, j))
            .all(|j| disc(c, j).distance_squared(p) >= min_d2)
}

/// What a seed is for: the executor's noise, the closed loop's observations
/// and a planner's particles never share one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// The world of an execution trial and its actuation noise.
    Execution,
    /// What a closed-loop executor observes between pushes.
    Observation,
    /// A robust planner's particles.
    Particles,
}

impl Stream {
    fn tag(self) -> &'static str {
        match self {
            Stream::Execution => "execution",
            Stream::Observation => "observation",
            Stream::Particles => "particles",
        }
    }
}

/// The seeds of one scene × planner: from the run's seed, the scene file's
/// name (not its path, so `./scenes/x.json` draws as `scenes/x.json` does)
/// and the planner's name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoiseSeeds {
    base: u64,
}

impl NoiseSeeds {
    /// Seeds for `seed`, the scene file named `scene_file` and `planner`.
    pub fn new(seed: u64, scene_file: &str, planner: &str) -> Self {
        let name = std::path::Path::new(scene_file)
            .file_name()
            .map_or_else(|| scene_file.into(), |n| n.to_string_lossy());
        let mut h = fnv(FNV_OFFSET, name.as_bytes());
        h = fnv(h, &[0]);
        h = fnv(h, planner.as_bytes());
        NoiseSeeds {
            base: splitmix(h ^ splitmix(seed)),
        }
    }

    /// The seed of draw `index` of `stream` (a trial, or a trial's step).
    pub fn seed(&self, stream: Stream, index: u64) -> u64 {
        splitmix(fnv(self.base, stream.tag().as_bytes()) ^ splitmix(index))
    }

    /// A generator for draw `index` of `stream`.
    pub fn rng(&self, stream: Stream, index: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(self.seed(stream, index))
    }
}

use crate::hash::{FNV_OFFSET, fnv1a as fnv};

fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
