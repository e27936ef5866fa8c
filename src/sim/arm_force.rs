use std::collections::VecDeque;

/// The arm's contact force as a compliant arm feels it: the contact impulses
/// of the last steps over the time they span, a moving average over a window
/// of fixed length in seconds.
///
/// One step's impulse over its step is not a force a robot feels: a stiff
/// contact solve resolves a collision in one step, and the shorter the step
/// the larger that spike. Averaged over a window several steps long, the
/// reading of a steady push is the same at any step, and the stall set with
/// it (docs/physics.md, "The force limit").
#[derive(Clone, Debug)]
pub struct ArmForce {
    impulses: VecDeque<f64>,
    steps: usize,
    span: f64,
    sum: f64,
}

impl ArmForce {
    /// A filter over `window` seconds of steps `dt` long: the whole steps
    /// that cover the window, one at least.
    pub fn new(window: f64, dt: f64) -> Self {
        let steps = ((window / dt) - 1e-9).ceil().max(1.0) as usize;
        ArmForce {
            impulses: VecDeque::with_capacity(steps),
            steps,
            span: steps as f64 * dt,
            sum: 0.0,
        }
    }

    /// Adds one step's contact impulse (N·s); the force over the window (N).
    /// Before the window has filled, the steps not yet taken count as no
    /// contact, as the arm starts free.
    pub fn push(&mut self, impulse: f64) -> f64 {
        if self.impulses.len() == self.steps {
            self.sum -= self.impulses.pop_front().unwrap_or(0.0);
        }
        self.impulses.push_back(impulse);
        self.sum += impulse;
        self.sum.max(0.0) / self.span
    }
}

#[cfg(test)]
mod tests {
    use super::ArmForce;

    #[test]
    fn a_steady_push_reads_the_same_force_at_any_step() {
        for dt in [1.0 / 60.0, 1.0 / 240.0, 1.0 / 500.0] {
            let mut f = ArmForce::new(0.05, dt);
            let mut last = 0.0;
            for _ in 0..200 {
                last = f.push(5.0 * dt);
            }
            assert!((last - 5.0).abs() < 1e-9, "dt {dt}: {last}");
        }
    }

    #[test]
    fn a_one_step_spike_is_spread_over_the_window() {
        let dt = 1.0 / 500.0;
        let mut f = ArmForce::new(0.04, dt);
        // 0.2 N·s in one step reads as 100 N from that step alone.
        let spike = f.push(0.2);
        assert!((spike - 5.0).abs() < 1e-9, "{spike}");
        for _ in 0..20 {
            f.push(0.0);
        }
        assert!(f.push(0.0).abs() < 1e-12, "the spike has left the window");
    }
}
