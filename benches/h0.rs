//! H0 on uniform random clouds of 10 to 5,000 points, and `inspect`'s analysis
//! over the whole 121-scene suite.
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::DVec2;
use phpush::analysis::{Analysis, TopologyParams};
use phpush::scene::{load_scene, scene_files};
use phpush::topology::h0_deaths;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn h0(c: &mut Criterion) {
    let mut group = c.benchmark_group("h0");
    for n in [10usize, 100, 1000, 5000] {
        let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
        let p: Vec<DVec2> = (0..n)
            .map(|_| DVec2::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)))
            .collect();
        group.bench_with_input(BenchmarkId::from_parameter(n), &p, |b, p| {
            b.iter(|| h0_deaths(p))
        });
    }
    group.finish();
}

fn inspect_suite(c: &mut Criterion) {
    let files = scene_files(&["scenes".into()]).expect("scenes/ is readable");
    let scenes: Vec<_> = files
        .iter()
        .map(|f| load_scene(f).expect("valid scene"))
        .collect();
    let params = TopologyParams::default();
    c.bench_function("inspect_suite_121", |b| {
        b.iter(|| {
            scenes
                .iter()
                .map(|s| {
                    let cfg = s.config();
                    Analysis::new(s, &cfg, &params).pushes(s, &cfg).len()
                })
                .sum::<usize>()
        })
    });
}

criterion_group!(benches, h0, inspect_suite);
criterion_main!(benches);
