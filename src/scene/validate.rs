use std::collections::HashMap;

use super::Scene;
use crate::error::readable;

/// Centres closer than 2r by more than this overlap.
pub(crate) const OVERLAP_TOL: f64 = 1e-6;
/// Largest accepted magnitude of any coordinate, in metres.
const MAX_LENGTH: f64 = 1000.0;
/// A size (the shelf's, a cylinder's, the arm's; m): every rollout's steps
/// grow with the shelf over the smallest of them, so both ends are bounded.
/// `phpush gen` makes shelves up to the same 100 m.
const SIZE: (f64, f64) = (1e-3, 100.0);
/// The arm's tip speed (m/s): below 1 cm/s a plan's simulated time, and so
/// every rollout and replay, grows without a bound a planner's time limit
/// can stop; above 10 m/s no shelf arm moves.
const SPEED: (f64, f64) = (0.01, 10.0);
/// The arm's stall force (N), from a feather's touch to far past any push.
const FORCE: (f64, f64) = (0.01, 10_000.0);
/// The time to close or open the tool (s).
const GRASP_TIME: (f64, f64) = (0.0, 600.0);
/// Most obstacles a scene may hold. Every rollout simulates them all, so a
/// larger scene would plan for hours; it is refused up front instead.
pub const MAX_OBSTACLES: usize = 10_000;

type Check = std::result::Result<(), String>;

/// Checks everything docs/design.md requires of a scene; the message names the culprit.
pub(super) fn validate(s: &Scene) -> Check {
    if s.units != "m" {
        return Err(format!(
            "units must be \"m\" (metres), found \"{}\"",
            s.units
        ));
    }
    positive("shelf.depth", s.shelf.depth)?;
    positive("shelf.width", s.shelf.width)?;
    positive("object_radius", s.object_radius)?;
    positive("object_height", s.object_height)?;
    positive("arm.radius", s.arm.radius)?;
    positive("arm.gripper_width", s.arm.gripper_width)?;
    within("arm.speed", s.arm.speed, SPEED, "m/s")?;
    within("arm.max_force", s.arm.max_force, FORCE, "N")?;
    positive("arm.gripper_aperture", s.arm.gripper_aperture)?;
    within("arm.grasp_time", s.arm.grasp_time, GRASP_TIME, "s")?;
    if let Some(p) = s.arm.place {
        finite_point("arm.place", p)?;
        let r = s.object_radius;
        let beside = p[1] < -r || p[1] > s.shelf.width + r;
        if p[0] > -r && !beside {
            return Err(format!(
                "arm.place {p:?} is on the shelf: a picked cylinder is set down outside it (x < -{r} m, or beyond a side wall)"
            ));
        }
    }
    if let Some(z) = s.arm.push_height {
        positive("arm.push_height", z)?;
        if z > s.object_height {
            return Err(format!(
                "arm.push_height {z} m is above the cylinders' height {} m",
                s.object_height
            ));
        }
    }
    let w = s.corridor_half_width();
    if 2.0 * w > s.shelf.width {
        return Err(format!(
            "shelf.width {} m is narrower than the arm's corridor 2w = {} m",
            s.shelf.width,
            2.0 * w
        ));
    }
    if s.obstacles.len() > MAX_OBSTACLES {
        return Err(format!(
            "{} obstacles is more than phpush plans for (at most {MAX_OBSTACLES})",
            s.obstacles.len()
        ));
    }
    finite_point("target", s.target)?;
    for (i, p) in s.obstacles.iter().enumerate() {
        finite_point(&format!("obstacle {i}"), *p)?;
    }
    inside_walls("the target", s.target, s)?;
    for (i, p) in s.obstacles.iter().enumerate() {
        inside_walls(&format!("obstacle {i}"), *p, s)?;
    }
    no_overlaps(s)
}

fn positive(name: &str, v: f64) -> Check {
    if !v.is_finite() || v <= 0.0 {
        return Err(format!(
            "{name} must be a positive number of metres, found {}",
            readable(v)
        ));
    }
    if !(SIZE.0..=SIZE.1).contains(&v) {
        return Err(format!(
            "{name} = {} m is out of range ({} mm to {} m)",
            readable(v),
            SIZE.0 * 1e3,
            SIZE.1
        ));
    }
    Ok(())
}

/// `v` within `(lo, hi)`, inclusive, in `unit`.
fn within(name: &str, v: f64, (lo, hi): (f64, f64), unit: &str) -> Check {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(format!(
            "{name} must be between {lo} and {hi} {unit}, found {}",
            readable(v)
        ))
    }
}

fn finite_point(name: &str, p: [f64; 2]) -> Check {
    if p.iter().any(|c| !c.is_finite() || c.abs() > MAX_LENGTH) {
        return Err(format!(
            "{name} has a non-finite or out-of-range coordinate {p:?}"
        ));
    }
    Ok(())
}

fn inside_walls(name: &str, p: [f64; 2], s: &Scene) -> Check {
    let r = s.object_radius;
    let [x, y] = p;
    let outside = [
        (r - y, "outside the S wall"),
        (y + r - s.shelf.width, "outside the N wall"),
        (x + r - s.shelf.depth, "outside the back wall"),
        (r - x, "over the open edge"),
    ];
    for (excess, side) in outside {
        if excess > OVERLAP_TOL {
            return Err(format!("{name} lies {} {side}", length(excess)));
        }
    }
    Ok(())
}

/// Finds the first overlapping pair (by index) with a uniform grid, so 10⁵ obstacles stay fast.
fn no_overlaps(s: &Scene) -> Check {
    let r = s.object_radius;
    let cell = 2.0 * r;
    let key = |p: [f64; 2]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
    // Index 0 is the target, obstacle i is i + 1, so reports can name either.
    let points: Vec<[f64; 2]> = std::iter::once(s.target)
        .chain(s.obstacles.iter().copied())
        .collect();
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i);
    }
    let mut first: Option<(usize, usize, f64)> = None;
    for (i, p) in points.iter().enumerate() {
        let (cx, cy) = key(*p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in grid.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                    if j <= i {
                        continue;
                    }
                    let d = ((p[0] - points[j][0]).powi(2) + (p[1] - points[j][1]).powi(2)).sqrt();
                    let depth = 2.0 * r - d;
                    if depth > OVERLAP_TOL && first.is_none_or(|(a, b, _)| (i, j) < (a, b)) {
                        first = Some((i, j, depth));
                    }
                }
            }
        }
    }
    match first {
        None => Ok(()),
        Some((i, j, depth)) => {
            let name = |k: usize| {
                if k == 0 {
                    "the target".to_string()
                } else {
                    format!("obstacle {}", k - 1)
                }
            };
            Err(format!(
                "{} overlaps {} by {:.1} mm",
                name(i),
                name(j),
                depth * 1e3
            ))
        }
    }
}

/// A small length for a message: millimetres, or micrometres below 0.05 mm.
fn length(m: f64) -> String {
    if m >= 5e-5 {
        format!("{:.1} mm", m * 1e3)
    } else {
        format!("{:.1} µm", m * 1e6)
    }
}
