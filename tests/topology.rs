//! H0 against hand-computed diagrams and a brute-force reference, the paper's
//! worked example of R_ν and R_{ν,h}, and clusters at a radius.
use glam::DVec2;
use phpush::topology::{Components, candidate_radii, h0_bars, h0_deaths, persistent_radii};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn pts(v: &[[f64; 2]]) -> Vec<DVec2> {
    v.iter().map(|p| DVec2::from(*p)).collect()
}

/// Prim's algorithm over all pairs: a different route to the same MST weights.
fn brute_deaths(p: &[DVec2]) -> Vec<f64> {
    let n = p.len();
    if n == 0 {
        return vec![];
    }
    let mut best = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let mut out = Vec::new();
    best[0] = 0.0;
    for _ in 0..n {
        let i = (0..n)
            .filter(|&i| !done[i])
            .min_by(|&a, &b| best[a].total_cmp(&best[b]))
            .unwrap();
        done[i] = true;
        out.push(best[i]);
        for j in 0..n {
            if !done[j] {
                best[j] = best[j].min(p[i].distance(p[j]));
            }
        }
    }
    out.remove(0);
    out.retain(|&d| d > 0.0);
    out.sort_by(f64::total_cmp);
    out
}

fn assert_close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
    }
}

#[test]
fn empty_and_single_point() {
    assert!(h0_bars(&[]).is_empty());
    let one = h0_bars(&pts(&[[0.3, 0.2]]));
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].birth, 0.0);
    assert!(one[0].death.is_infinite());
}

#[test]
fn hand_computed_diagrams() {
    // Two points 0.5 apart: one finite bar [0, 0.5) and the essential bar.
    let b = h0_bars(&pts(&[[0.0, 0.0], [0.3, 0.4]]));
    assert_eq!(b.len(), 2);
    assert!((b[0].death - 0.5).abs() < 1e-15 && b[1].death.is_infinite());
    // Collinear at 0, 1, 3, 6: gaps 1, 2, 3.
    assert_close(
        &h0_deaths(&pts(&[[6.0, 0.0], [0.0, 0.0], [3.0, 0.0], [1.0, 0.0]])),
        &[1.0, 2.0, 3.0],
    );
    // Equilateral triangle of side 1: two bars die at 1.
    let h = 3f64.sqrt() / 2.0;
    assert_close(
        &h0_deaths(&pts(&[[0.0, 0.0], [1.0, 0.0], [0.5, h]])),
        &[1.0, 1.0],
    );
    // Duplicates die at 0 and are dropped, as Ripser does.
    assert_close(
        &h0_deaths(&pts(&[
            [0.0, 0.0],
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 0.0],
            [0.0, 0.0],
        ])),
        &[1.0],
    );
    // A 3×3 unit grid: eight merges at exactly 1.
    let grid: Vec<[f64; 2]> = (0..9).map(|k| [(k % 3) as f64, (k / 3) as f64]).collect();
    assert_close(&h0_deaths(&pts(&grid)), &[1.0; 8]);
}

#[test]
fn matches_brute_force_on_random_clouds() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for &n in &[2usize, 5, 17, 47, 48, 49, 100, 400, 1500] {
        let p: Vec<DVec2> = (0..n)
            .map(|_| DVec2::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)))
            .collect();
        assert_close(&h0_deaths(&p), &brute_deaths(&p));
    }
}

#[test]
fn matches_brute_force_on_degenerate_clouds() {
    // Large grids (many equal distances, cocircular quadruples) take the Delaunay path.
    let grid: Vec<DVec2> = (0..400)
        .map(|k| DVec2::new((k % 20) as f64 * 0.05, (k / 20) as f64 * 0.05))
        .collect();
    assert_close(&h0_deaths(&grid), &brute_deaths(&grid));
    // All collinear, irregular gaps.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let line: Vec<DVec2> = (0..200)
        .map(|_| DVec2::splat(rng.random_range(0.0..1.0)))
        .collect();
    assert_close(&h0_deaths(&line), &brute_deaths(&line));
    // Many duplicates among a larger cloud.
    let dup: Vec<DVec2> = (0..300)
        .map(|k| DVec2::new((k % 37) as f64 * 0.1, ((k * 7) % 11) as f64 * 0.3))
        .collect();
    assert_close(&h0_deaths(&dup), &brute_deaths(&dup));
}

#[test]
fn paper_worked_example() {
    // Deaths whose gaps give R_0.015 = {0.064, 0.086, 0.121, 0.14} (paper, Fig. 5).
    let deaths = [0.05, 0.055, 0.064, 0.086, 0.121, 0.14];
    let r = persistent_radii(&deaths, 0.015);
    assert_eq!(r, vec![0.064, 0.086, 0.121, 0.14]);
    assert_eq!(candidate_radii(&r, 0.08), vec![0.086, 0.121, 0.14]);
}

#[test]
fn last_merge_always_persists_and_ties_collapse() {
    assert_eq!(persistent_radii(&[0.1], 0.015), vec![0.1]);
    assert_eq!(persistent_radii(&[0.07, 0.07, 0.07], 0.015), vec![0.07]);
    assert!(persistent_radii(&[], 0.015).is_empty());
    // Every radius at or below h is dropped: the region becomes one group.
    assert!(candidate_radii(&[0.05, 0.0798], 0.0798).is_empty());
}

#[test]
fn components_and_closest_cluster() {
    let p = pts(&[[0.1, 0.0], [0.16, 0.0], [0.4, 0.0], [0.46, 0.0], [0.7, 0.0]]);
    let c = Components::at_radius(&p, 0.06 + 1e-12);
    assert_eq!(c.groups, vec![vec![0, 1], vec![2, 3], vec![4]]);
    // Edges of length exactly r join (single linkage with ≤ r).
    let d = p[0].distance(p[1]);
    assert_eq!(Components::at_radius(&p, d).groups[0], vec![0, 1]);
    assert_eq!(c.closest(&p, DVec2::new(0.0, 0.0)), Some(&[0usize, 1][..]));
    assert_eq!(c.closest(&p, DVec2::new(0.8, 0.0)), Some(&[4usize][..]));
    assert_eq!(Components::at_radius(&p, f64::INFINITY).groups.len(), 1);
}

#[test]
fn matches_ripser_py_fixtures() {
    // Written by `python3 benches/ripser_compare.py --fixtures` from ripser.py's
    // own output; ripser computes in f32, hence the 2e-6 tolerance.
    let text = std::fs::read_to_string("tests/data/ripser_h0.json").unwrap();
    let cases: serde_json::Value = serde_json::from_str(&text).unwrap();
    for case in cases.as_array().unwrap() {
        let p: Vec<DVec2> = case["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|q| DVec2::new(q[0].as_f64().unwrap(), q[1].as_f64().unwrap()))
            .collect();
        let want: Vec<f64> = case["deaths"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d.as_f64().unwrap())
            .collect();
        let got = h0_deaths(&p);
        assert_eq!(got.len(), want.len(), "{}", case["name"]);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 2e-6, "{}: {g} vs {w}", case["name"]);
        }
    }
}

/// The clouds that defeat a plain triangulation: a uniform cloud with one
/// point near 1e-200 (below what spade takes), points on one line, heavy
/// duplication, coordinates of 1e-150 and of 1e150, and an integer grid.
fn pathological(n: usize, seed: u64) -> Vec<(&'static str, Vec<DVec2>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut uniform: Vec<DVec2> = (0..n)
        .map(|_| DVec2::new(rng.random(), rng.random()))
        .collect();
    uniform.push(DVec2::new(1e-200, 1e-200));
    let line: Vec<DVec2> = (0..n)
        .map(|_| {
            let t: f64 = rng.random_range(-1.0..1.0);
            DVec2::new(3.0 * t + 1.0, -2.0 * t)
        })
        .collect();
    let copies: Vec<DVec2> = (0..n)
        .map(|i| DVec2::new((i % 7) as f64 * 0.1, (i % 5) as f64 * 0.3))
        .collect();
    let tiny: Vec<DVec2> = (0..n)
        .map(|_| DVec2::new(rng.random::<f64>() * 1e-150, rng.random::<f64>() * 1e-150))
        .collect();
    let huge: Vec<DVec2> = (0..n)
        .map(|_| DVec2::new(rng.random::<f64>() * 1e150, rng.random::<f64>() * 1e150))
        .collect();
    let side = (n as f64).sqrt() as usize;
    let grid: Vec<DVec2> = (0..side * side)
        .map(|i| DVec2::new((i % side) as f64, (i / side) as f64))
        .collect();
    vec![
        ("uniform + 1e-200", uniform),
        ("collinear", line),
        ("duplicates", copies),
        ("1e-150 range", tiny),
        ("1e150 range", huge),
        ("grid", grid),
    ]
}

#[test]
fn pathological_clouds_match_brute_force() {
    for (name, p) in pathological(1500, 3) {
        let (got, want) = (h0_deaths(&p), brute_deaths(&p));
        assert_eq!(got.len(), want.len(), "{name}");
        for (x, y) in got.iter().zip(&want) {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(f64::MIN_POSITIVE),
                "{name}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn pathological_clouds_of_100000_points_stay_near_linear() {
    // All pairs would be 5·10⁹ edges (120 GB): finishing at all shows the
    // edges stay O(n). The count of deaths is checked against the points.
    for (name, p) in pathological(100_000, 4) {
        let mut unique = p.clone();
        unique.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        unique.dedup();
        let deaths = h0_deaths(&p);
        assert_eq!(deaths.len(), unique.len() - 1, "{name}");
        assert!(deaths.windows(2).all(|w| w[0] <= w[1]), "{name}");
    }
    // The memory bound: this test process's peak resident set. All pairs of
    // 10⁵ points would need about 120 GB; O(n) edges need a few MB, so 512 MiB
    // leaves room for the other tests of this binary running beside it.
    match peak_rss_kib() {
        Some(kib) => assert!(kib < 512 * 1024, "peak RSS {kib} KiB"),
        None => println!("skipped the memory bound: /proc/self/status has no VmHWM here"),
    }
}

/// Peak resident set of this process (KiB), from Linux's /proc.
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
