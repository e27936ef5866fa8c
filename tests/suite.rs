//! Every file under scenes/ loads and validates, the suite has the paper's
//! 121 scenes beside the 50 of the dense tier, and the generated folders are
//! exactly what `gen` makes.
use std::path::{Path, PathBuf};

use phpush::generate::{Kind, generate_suite};
use phpush::region::{Tilt, path_region};
use phpush::scene::{Scene, load_scene, scene_files};

fn folder(name: &str) -> Vec<(PathBuf, Scene)> {
    let files = scene_files(&[Path::new("scenes").join(name)]).unwrap();
    files
        .into_iter()
        .map(|f| {
            let s = load_scene(&f).unwrap_or_else(|e| panic!("{e}"));
            (f, s)
        })
        .collect()
}

#[test]
fn all_171_scenes_load_and_validate() {
    let all = scene_files(&["scenes".into()]).unwrap();
    assert_eq!(all.len(), 171);
    for f in &all {
        load_scene(f).unwrap_or_else(|e| panic!("{e}"));
    }
    let counts: Vec<usize> = ["fig1", "papallas", "simple", "random", "dense"]
        .iter()
        .map(|d| folder(d).len())
        .collect();
    assert_eq!(counts, vec![1, 10, 10, 100, 50]);
}

#[test]
fn the_dense_tier_is_what_its_generator_promises_and_rebuilds_from_its_seed() {
    let files = folder("dense");
    let rebuilt = generate_suite(Kind::Dense, 50, 2027);
    for ((f, s), again) in files.iter().zip(&rebuilt) {
        let what = f.display();
        assert!((15..=25).contains(&s.obstacles.len()), "{what}");
        assert_eq!((s.shelf.depth, s.shelf.width), (0.594, 0.584), "{what}");
        let t = s.config().target;
        assert!(
            t.x >= 2.0 * s.shelf.depth / 3.0,
            "{what}: target in the back third"
        );
        // The corridor is a cylinder's diameter off both side walls.
        let side = s.corridor_half_width() + 2.0 * s.object_radius;
        assert!(t.y >= side && t.y <= s.shelf.width - side, "{what}");
        let r = path_region(s, &s.config());
        assert!(r.obstacles.len() >= 3, "{what}: at least three blockers");
        assert_eq!(
            again.obstacles, s.obstacles,
            "{what} rebuilds from seed 2027"
        );
    }
}

#[test]
fn fig1_has_a_deep_target_behind_clusters() {
    let (_, s) = &folder("fig1")[0];
    let r = path_region(s, &s.config());
    assert!(s.target[0] > 0.8 * s.shelf.depth);
    assert!((9..=12).contains(&s.obstacles.len()));
    assert!(r.obstacles.len() >= 6);
}

fn regenerates(kind: Kind, count: usize, seed: u64) {
    let made = generate_suite(kind, count, seed);
    let stored = folder(kind.name());
    assert_eq!(made.len(), stored.len());
    for (m, (f, s)) in made.iter().zip(&stored) {
        assert_eq!(m, s, "{} differs from the generator's output", f.display());
    }
}

#[test]
fn simple_scenes_are_what_gen_makes_and_meet_the_spec() {
    regenerates(Kind::Simple, 10, 101);
    for (f, s) in folder("simple") {
        let w = s.corridor_half_width();
        assert_eq!(s.obstacles.len(), 3, "{}", f.display());
        assert!(s.target[1] >= w && s.shelf.width - s.target[1] >= w);
        let r = path_region(&s, &s.config());
        assert_eq!(r.tilt, Tilt::Straight);
        assert!(!r.obstacles.is_empty(), "{} has no blocker", f.display());
    }
}

#[test]
fn random_scenes_are_what_gen_makes_and_meet_the_spec() {
    regenerates(Kind::Random, 100, 1);
    for (f, s) in folder("random") {
        assert!((8..=14).contains(&s.obstacles.len()), "{}", f.display());
        assert!(s.target[0] >= 2.0 * s.shelf.depth / 3.0, "{}", f.display());
        let r = path_region(&s, &s.config());
        assert!(
            r.obstacles.len() >= 2,
            "{} has fewer than 2 blockers",
            f.display()
        );
        assert!(s.seed.is_some() && s.generator.is_some());
    }
}
