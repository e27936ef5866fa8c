/// R_ν: every finite death d_i with d_{i+1} − d_i > ν, taking d_{k+1} = ∞, so
/// the last merge always counts. `deaths` must be ascending.
pub fn persistent_radii(deaths: &[f64], nu: f64) -> Vec<f64> {
    deaths
        .iter()
        .enumerate()
        .filter(|&(i, &d)| deaths.get(i + 1).is_none_or(|&next| next - d > nu))
        .map(|(_, &d)| d)
        .collect()
}

/// R_{ν,h}: the persistent radii above h, wide enough for the gripper.
pub fn candidate_radii(persistent: &[f64], h: f64) -> Vec<f64> {
    persistent.iter().copied().filter(|&r| r > h).collect()
}
