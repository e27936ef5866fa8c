use phpush::planner::root_candidate_jobs;
use phpush::region::path_region;
use phpush::scene::{load_scene, scene_files};
use phpush::sim::{PhysicsParams, QuasiStaticSim, RapierSim, Simulator};
fn main() {
    let scenes: Vec<_> = scene_files(&["scenes".into()])
        .unwrap()
        .iter()
        .map(|f| load_scene(f).unwrap())
        .collect();
    let jobs: Vec<_> = root_candidate_jobs(&scenes);
    let p = PhysicsParams::default();
    let r = RapierSim::new(p).run(&jobs).unwrap();
    for (mu, it) in [(0.3, 4), (0.3, 8), (0.3, 16), (0.3, 32), (0.5, 16)] {
        let q = QuasiStaticSim {
            params: PhysicsParams {
                contact_friction: mu,
                iterations: it,
                ..p
            },
        }
        .run(&jobs)
        .unwrap();
        let (mut agree, mut sum, mut cnt, mut tagree) = (0, 0.0, 0, 0);
        for (j, (a, b)) in jobs.iter().zip(q.iter().zip(&r)) {
            let region = path_region(j.scene, &j.start);
            let outside = |c: &phpush::scene::Config| {
                region
                    .obstacles
                    .iter()
                    .map(|&i| !region.contains(c.obstacles[i]))
                    .collect::<Vec<_>>()
            };
            if outside(&a.end) == outside(&b.end) {
                agree += 1;
            }
            let ts = |c: &phpush::scene::Config| c.target.distance(j.start.target) > 0.005;
            if ts(&a.end) == ts(&b.end) {
                tagree += 1;
            }
            for (x, y) in a.end.obstacles.iter().zip(&b.end.obstacles) {
                sum += x.distance(*y);
                cnt += 1;
            }
        }
        println!(
            "mu {mu} it {it}: agree {:.1}%, target-moved agree {:.1}%, mean diff {:.4} m",
            100.0 * agree as f64 / jobs.len() as f64,
            100.0 * tagree as f64 / jobs.len() as f64,
            sum / cnt as f64
        );
    }
}
