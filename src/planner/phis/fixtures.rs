//! Settings the tests of PHIS's parts share.

use super::*;
use crate::uncertainty::Uncertainty;

/// 5 mm of pose and actuation noise, the robust planners' defaults otherwise.
pub(super) fn noisy() -> PlanSettings {
    PlanSettings {
        uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
        ..PlanSettings::default()
    }
}
