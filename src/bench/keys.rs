//! What makes a result line one run, and which shard of a run owns it.

use crate::report::{NoiseLevel, SolveReport};

/// What makes a result line one run: the scene, the planner and the
/// conditions (noise, open or closed loop), so a resume or a merge keeps
/// the lines of each noise level apart.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PairKey {
    /// The scene file, as the line names it.
    pub scene: String,
    /// The planner's name.
    pub planner: String,
    /// The noise level and loop ([`condition`]).
    pub condition: String,
}

/// The key of a result line.
pub fn key(r: &SolveReport) -> PairKey {
    PairKey {
        scene: r.scene.clone(),
        planner: r.planner.clone(),
        condition: condition(r.noise, r.closed_loop),
    }
}

/// A noise level and loop as the table prints them: σ_p/σ_a in mm (one
/// number when they are equal), "F=…" under model noise, and "closed" for
/// a closed loop.
pub fn condition(noise: NoiseLevel, closed_loop: bool) -> String {
    let (p, a) = (noise.pose * 1e3, noise.actuation * 1e3);
    let mut c = if p == a {
        format!("{p}")
    } else {
        format!("{p}/{a}")
    };
    if noise.model > 0.0 {
        c.push_str(&format!(" F={}", noise.model));
    }
    if closed_loop {
        c.push_str(" closed");
    }
    c
}

/// `--shard K/N`: every N-th scene × planner pair in the run's fixed order,
/// starting at the K-th (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1 ≤ k ≤ n.
    pub k: usize,
    /// Shards in all.
    pub n: usize,
}

impl Shard {
    /// True when pair number `index` (0-based, in canonical order) is this shard's.
    pub fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' is not K/N with 1 ≤ K ≤ N (for example 2/8)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}
