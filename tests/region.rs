//! Algorithm 1 against hand-computed answers (0.6 m shelf, w = 0.07).
use crate::common;

use common::scene;
use glam::DVec2;
use phpush::region::{Tilt, path_region, path_region_with};

const EPS: f64 = 1e-12;

#[test]
fn centred_target_is_a_straight_band() {
    let s = scene(
        [0.5, 0.3],
        &[[0.2, 0.3], [0.2, 0.40], [0.55, 0.3], [0.45, 0.25]],
    );
    let r = path_region(&s, &s.config());
    assert_eq!(r.tilt, Tilt::Straight);
    assert_eq!(r.angle(), 0.0);
    assert_eq!(r.gripper, DVec2::new(0.0, 0.3));
    assert!((r.band.min.y - 0.23).abs() < EPS && (r.band.max.y - 0.37).abs() < EPS);
    assert!((r.band.min.x - 0.0).abs() < EPS && (r.band.max.x - 0.5).abs() < EPS);
    // (0.2, 0.40) is 0.1 from the centre line; (0.55, 0.3) is behind the target.
    assert_eq!(r.obstacles, vec![0, 3]);
}

#[test]
fn obstacle_exactly_on_the_band_edge_is_inside() {
    // 0.3 ± 0.07: on the edges counts as in, 0.1 mm beyond does not; x = target.x is out.
    let s = scene(
        [0.5, 0.3],
        &[
            [0.1, 0.37],
            [0.2, 0.23],
            [0.3, 0.3701],
            [0.4, 0.2299],
            [0.5, 0.3 + 0.065],
        ],
    );
    let r = path_region(&s, &s.config());
    assert_eq!(r.obstacles, vec![0, 1]);
}

#[test]
fn target_against_the_back_wall() {
    // x + r = depth: the target touches the back wall, the band runs to x = 0.57.
    let s = scene([0.57, 0.3], &[[0.5, 0.3]]);
    let r = path_region(&s, &s.config());
    assert_eq!(r.tilt, Tilt::Straight);
    assert!((r.band.max.x - 0.57).abs() < EPS);
    assert_eq!(r.obstacles, vec![0]);
}

#[test]
fn no_blockers_gives_an_empty_region() {
    let s = scene([0.5, 0.3], &[[0.2, 0.1], [0.3, 0.5], [0.58 - 0.01, 0.3]]);
    let r = path_region(&s, &s.config());
    assert!(r.obstacles.is_empty());
}

// Target (0.5, 0.55) on a 0.6 m shelf: 0.05 from the N wall, within w = 0.07.
// By hand: ρ = √(0.5² + 0.55²) = 0.7433034, atan2(0.55, 0.5) = 0.8329813,
// asin(0.07/ρ) = 0.0943140, so φ = 0.7386673 rad; X[g] = (0, w / cos φ) = (0, 0.0946756).
const PHI: f64 = 0.738_667_3;
const GRIPPER_Y: f64 = 0.094_675_6;

#[test]
fn target_near_north_wall_tilts_up() {
    let s = scene([0.5, 0.55], &[]);
    let r = path_region(&s, &s.config());
    assert_eq!(r.tilt, Tilt::North);
    assert!((r.angle() - PHI).abs() < 1e-6, "φ = {}", r.angle());
    assert!((r.gripper.y - GRIPPER_Y).abs() < 1e-6, "g = {}", r.gripper);
    // The target lies w above ℓ (through the S opening corner) and the band is [0, 2w].
    assert!((r.target_local.y - 0.07).abs() < 1e-12);
    assert!(r.band.min.y.abs() < 1e-12 && (r.band.max.y - 0.14).abs() < 1e-12);
    let line = DVec2::from_angle(PHI);
    let dist = line.perp_dot(DVec2::new(0.5, 0.55));
    assert!((dist - 0.07).abs() < 1e-6);
}

#[test]
fn tilted_membership_uses_the_rotated_frame() {
    let on_centre = DVec2::new(0.25, 0.07).rotate(DVec2::from_angle(PHI));
    let above = DVec2::new(0.25, 0.145).rotate(DVec2::from_angle(PHI));
    // Straight test would take (0.3, 0.5) (|y − 0.55| < w) but it is 0.14 m off ℓ's band.
    let s = scene([0.5, 0.55], &[on_centre.into(), above.into(), [0.3, 0.5]]);
    let r = path_region(&s, &s.config());
    assert_eq!(r.obstacles, vec![0]);
}

#[test]
fn target_near_south_wall_mirrors_the_north_case() {
    let s = scene([0.5, 0.05], &[[0.3, 0.2]]);
    let r = path_region(&s, &s.config());
    assert_eq!(r.tilt, Tilt::South);
    assert!((r.angle() + PHI).abs() < 1e-6, "φ = {}", r.angle());
    assert!((r.gripper.y - (0.6 - GRIPPER_Y)).abs() < 1e-6);
    assert!((r.target_local.y + 0.07).abs() < 1e-12);
    // (0.3, 0.2) is the mirror image of (0.3, 0.4) in the north case.
    let north = scene([0.5, 0.55], &[[0.3, 0.4]]);
    let rn = path_region(&north, &north.config());
    assert_eq!(rn.obstacles, r.obstacles);
}

#[test]
fn within_w_of_a_wall_is_tilted() {
    let s = scene([0.5, 0.5301], &[]);
    assert_eq!(path_region(&s, &s.config()).tilt, Tilt::North);
    let s = scene([0.5, 0.52], &[]);
    assert_eq!(path_region(&s, &s.config()).tilt, Tilt::Straight);
}

#[test]
fn a_widened_region_takes_in_obstacles_just_outside_the_rule() {
    // One obstacle 5 mm outside the band, one 8 cm outside.
    let s = scene([0.5, 0.3], &[[0.3, 0.375], [0.3, 0.45]]);
    let cfg = s.config();
    let rule = path_region(&s, &cfg);
    assert!(rule.obstacles.is_empty());
    assert_eq!(path_region_with(&s, &cfg, 0.01).obstacles, vec![0]);
    assert_eq!(path_region_with(&s, &cfg, 0.2).obstacles, vec![0, 1]);
    let wide = path_region_with(&s, &cfg, 0.01);
    assert_eq!(rule.frame, wide.frame, "the same corridor, only wider");
    assert!(!phpush::reach::is_goal_with(&s, &cfg, 0.01) && phpush::reach::is_goal(&s, &cfg));
}
