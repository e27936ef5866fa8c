//! The robust planners' parameters.

/// Tunables of the robust planners (`rphia`, `rphis`), which PHIM's
/// validation shares, with their defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustParams {
    /// Particles per belief (K).
    pub particles: usize,
    /// Share of particles a robust plan must bring to the goal, in (0, 1].
    pub confidence: f64,
    /// Most nodes of a layer `rphis` expands, the likeliest first: each
    /// costs a batch of candidates × particles.
    pub beam: usize,
}

impl Default for RobustParams {
    fn default() -> Self {
        RobustParams {
            particles: 16,
            confidence: 0.9,
            beam: 4,
        }
    }
}
