//! The arm capsule against the shelf walls, in the shelf frame.

use glam::DVec2;

use crate::scene::Scene;

/// How far the arm capsule is kept off every wall (m).
pub const WALL_CLEARANCE: f64 = 0.001;

/// Where arm moves outside the shelf happen: the tip this far before the open
/// edge, so the capsule clears the wall ends.
pub fn outside_x(scene: &Scene) -> f64 {
    -(scene.arm.radius + 0.01)
}

/// Length of the modelled arm link behind the tip: long enough that its back
/// end is always outside the shelf.
pub fn arm_length(scene: &Scene) -> f64 {
    2.0 * (scene.shelf.depth + scene.shelf.width) + 1.0
}

/// The arm link as a segment `(back end, tip)` for a tip and unit heading.
pub fn arm_segment(scene: &Scene, tip: DVec2, heading: DVec2) -> (DVec2, DVec2) {
    (tip - heading * arm_length(scene), tip)
}

/// The three walls as segments on their inner faces.
pub fn wall_segments(scene: &Scene) -> [(DVec2, DVec2); 3] {
    let (d, w) = (scene.shelf.depth, scene.shelf.width);
    [
        (DVec2::new(0.0, 0.0), DVec2::new(d, 0.0)),
        (DVec2::new(0.0, w), DVec2::new(d, w)),
        (DVec2::new(d, 0.0), DVec2::new(d, w)),
    ]
}

/// Signed clearance between the arm capsule and the nearest wall (m): negative
/// when it cuts into one, or when the tip is beyond a wall.
pub fn arm_clearance(scene: &Scene, tip: DVec2, heading: DVec2) -> f64 {
    if beyond_walls(scene, tip) {
        return -1.0;
    }
    let (a, b) = arm_segment(scene, tip, heading);
    wall_segments(scene)
        .iter()
        .map(|&(p, q)| segment_distance(a, b, p, q))
        .fold(f64::INFINITY, f64::min)
        - scene.arm.radius
}

/// The least [`arm_clearance`] at the in-shelf waypoints (x ≥ 0) of an arm
/// path with `heading` (m; infinite for a path wholly outside): the waypoints
/// outside the shelf are where the arm moves clear of the walls' ends.
pub fn path_clearance(scene: &Scene, waypoints: &[DVec2], heading: DVec2) -> f64 {
    waypoints
        .iter()
        .filter(|p| p.x >= 0.0)
        .map(|&p| arm_clearance(scene, p, heading))
        .fold(f64::INFINITY, f64::min)
}

/// A tip past a wall's face: the arm went through it. Before the open edge
/// there are no walls, so a tip there beside the shelf (on its way to a
/// pick's place) is not past one.
fn beyond_walls(scene: &Scene, tip: DVec2) -> bool {
    tip.x > scene.shelf.depth || (tip.x >= 0.0 && (tip.y < 0.0 || tip.y > scene.shelf.width))
}

/// The chance that the arm, its tip drawn around `tip` with σ = `sigma` on
/// x and y (the actuation noise), touches a wall. Each wall's clearance is
/// taken as linear in the draw, with a gradient of unit length (exact for a
/// tip against a wall's face), and the walls as independent.
pub fn touch_probability(scene: &Scene, tip: DVec2, heading: DVec2, sigma: f64) -> f64 {
    // The link of a tip past a wall may not reach the wall's segment.
    if beyond_walls(scene, tip) {
        return 1.0;
    }
    let (a, b) = arm_segment(scene, tip, heading);
    let keeps_off: f64 = wall_segments(scene)
        .iter()
        .map(|&(p, q)| {
            let c = segment_distance(a, b, p, q) - scene.arm.radius;
            if sigma > 0.0 {
                1.0 - 0.5 * libm::erfc(c / (sigma * std::f64::consts::SQRT_2))
            } else if c >= 0.0 {
                1.0
            } else {
                0.0
            }
        })
        .product();
    1.0 - keeps_off
}

/// The chance that none of an arm path's in-shelf waypoints (those the
/// actuation noise moves) touches a wall, by [`touch_probability`].
pub fn wall_survival(scene: &Scene, waypoints: &[DVec2], heading: DVec2, sigma: f64) -> f64 {
    waypoints
        .iter()
        .filter(|p| p.x > 0.0)
        .map(|&p| 1.0 - touch_probability(scene, p, heading, sigma))
        .product()
}

/// Distance from point `p` to segment `ab`.
pub fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// Distance between segments `ab` and `cd` (0 when they cross).
pub fn segment_distance(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    let cross = |o: DVec2, p: DVec2, q: DVec2| (p - o).perp_dot(q - o);
    let (d1, d2) = (cross(a, b, c), cross(a, b, d));
    let (d3, d4) = (cross(c, d, a), cross(c, d, b));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    [
        point_segment_distance(a, c, d),
        point_segment_distance(b, c, d),
        point_segment_distance(c, a, b),
        point_segment_distance(d, a, b),
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min)
}
