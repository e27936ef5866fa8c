//! Small searches the tests of PHIM's phases share.

use super::*;

pub(super) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

pub(super) fn scene() -> Scene {
    crate::scene::toy_scene([0.5, 0.3], &[[0.25, 0.3]])
}

/// A root with two children of known statistics.
pub(super) fn toy(s: &Scene) -> PhimSearch<'_> {
    let mut search = PhimSearch::new(s, PlanSettings::default(), false);
    let mut child = |value: f64, visits: f64, prior: f64| {
        let mut n = search.nodes[0].clone();
        n.parent = Some(0);
        n.depth = 1;
        n.goal = false;
        n.expanded = false;
        n.stats = EdgeStats {
            visits,
            value,
            pending: 0.0,
            prior,
        };
        search.nodes.push(n);
        let id = search.nodes.len() - 1;
        search.nodes[0].children.push(id);
    };
    child(0.9, 3.0, 0.5); // q 0.3
    child(1.2, 3.0, 0.5); // q 0.4
    search.nodes[0].expanded = true;
    search.nodes[0].stats.visits = 6.0;
    search
}

/// A plan of `pushes` pushes whose every particle ends with the
/// obstacle `off` beyond the rule's edge of Π(X).
pub(super) fn replayed(search: &mut PhimSearch, pushes: usize, off: f64) -> Vec<Check> {
    use rand::SeedableRng;
    let s = search.scene;
    let push = Action {
        grasp: None,
        primitive: crate::planner::Primitive::Sweep,
        radius: None,
        objects: vec![0],
        direction: None,
        waypoints: vec![
            DVec2::new(-0.05, 0.3),
            DVec2::new(0.3, 0.3 + 0.01 * pushes as f64),
        ],
        heading: DVec2::X,
    };
    let mut end = s.config();
    end.obstacles[0].y = 0.3 + s.corridor_half_width() + off;
    search.found.push(Found {
        actions: vec![push; pushes],
        states: vec![end.clone(); pushes],
        clear: false,
        cost: pushes as f64,
    });
    let plan = search.found.len() - 1;
    (0..search.settings.robust.particles)
        .map(|j| Check {
            plan,
            state: end.clone(),
            physics: PhysicsDraw::NOMINAL,
            step: pushes,
            failed: false,
            exact: j == 0,
            variant: false,
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(j as u64),
            states: vec![end.clone(); pushes],
        })
        .collect()
}
