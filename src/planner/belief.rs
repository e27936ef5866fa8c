use glam::DVec2;
use rand_chacha::ChaCha8Rng;

use super::{Action, PlanSettings, PrimitiveSet, Rejections, Transition, judge, note};
use crate::analysis::Analysis;
use crate::push::Margins;
use crate::reach::is_goal_with;
use crate::region::{path_region, path_region_with};
use crate::scene::{Config, Scene};
use crate::sim::PhysicsDraw;
use crate::sim::{Job, Outcome};
use crate::uncertainty::{NoiseSeeds, Stream, Uncertainty};

/// How a search models the world: the exact nominal (the paper's planners
/// and the `+` ones), or a belief of particles (`rphia`, `rphis`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Model {
    /// Particles drawn at the root.
    pub particles: usize,
    /// The noise they are drawn with, and each push's actuation noise.
    pub noise: Uncertainty,
    /// Share of particles that must reach the goal.
    pub confidence: f64,
    /// Most nodes of a PHIS layer expanded (unbounded for the exact model).
    pub beam: usize,
    /// Extra half-width of Π(X) the search aims for
    /// ([`PlanSettings::clearance`]); 0 for the paper's planners.
    pub clearance: f64,
    /// The noise the candidates' extra margins are sized for: the robust
    /// model's own, and the noise an exact `+` search is told of.
    pub margins_for: Uncertainty,
    /// Least wall clearance of the arm (m) that every push of a preferred
    /// plan keeps; a plan that needs a push closer to a wall is the
    /// fallback, as one short of the clearance is. 0: no preference (the
    /// particles of a robust model judge the walls themselves).
    pub wall: f64,
    /// Whether picks are among the candidates ([`PlanSettings::picks`]).
    pub picks: bool,
}

/// How many standard deviations the robust planners' extra sweeps keep off
/// the walls (of the actuation noise, beyond the paper's 1 mm) and push
/// further past Π(X) (of the pose noise).
pub(crate) const MARGIN_SIGMAS: f64 = 3.0;

/// The smaller wall margins, in actuation deviations beyond the paper's
/// 1 mm, that an exact search told of noise also tries, for pushes that
/// have no room for [`MARGIN_SIGMAS`]: its fallback then comes as little
/// close to a wall as the scene allows. The robust planners try them too,
/// and their particles judge what each copy is worth. An in-shelf waypoint
/// 1 mm off a wall, drawn with σ_a on each axis, crosses it on 42% of
/// draws; 1 σ_a further off on 12%, 2 σ_a on 1.4% and 3 σ_a on 0.07%.
pub(crate) const FALLBACK_WALL_SIGMAS: [f64; 2] = [1.0, 2.0];

/// How many standard deviations of the arm's position against a cylinder
/// (pose and actuation noise together) the robust planners' extra sweeps
/// add to the gap between the insertion lane and the group they push. The
/// paper's lane passes 5 mm beside the group; with 5 mm of noise on each,
/// that gap is gone on about a fifth of draws, and a cylinder clipped on
/// the way in can be carried along the lane rather than swept out of Π(X)
/// (our reading; the measured effect is in BENCHMARKS.md as of 99fadd0,
/// "PHIM on the dense tier", where 1.5 also did better than 3).
pub(crate) const LANE_SIGMAS: f64 = 1.5;

/// How many standard deviations of the cylinder against the arm (pose and
/// actuation noise together) a pick told of noise reaches past the face it
/// sees ([`super::pick_margins`]): a face further than the tool reaches is
/// missed and the arm withdraws empty, one nearer is pushed ahead and
/// taken. A suction cup closes on a face at most 1.1 cm off it: stopping
/// 1 mm short as planned, at 5 mm of each noise (7.1 mm together) one pick
/// in 13 finds the face past that; at two deviations the cup is planned
/// 3.1 mm into the face (the arm pushes the cylinder that far) and one in
/// 44 does (normal tails; BENCHMARKS.md, "Picks", has what it does to
/// trials). A gripper's fingers reach 2.5 cm: its grasp stays as it is.
pub(crate) const GRASP_SIGMAS: f64 = 2.0;

impl Model {
    /// One exact particle: success is the nominal's.
    pub fn exact() -> Self {
        Model {
            particles: 1,
            noise: Uncertainty::default(),
            confidence: 1.0,
            beam: usize::MAX,
            clearance: 0.0,
            margins_for: Uncertainty::default(),
            wall: 0.0,
            picks: false,
        }
    }

    /// The exact model of the improved planners, which aim for
    /// `s.clearance`. Told of noise (`s.uncertainty`, as in trials and
    /// closed loops), they plan on the nominal still, with the copies of
    /// their sweeps kept [`MARGIN_SIGMAS`] actuation deviations further off
    /// the walls among their candidates (those copies again inserted
    /// [`LANE_SIGMAS`] further from the group), and prefer plans whose every push
    /// keeps that margin. Without such a plan they take the one that comes
    /// least close to a wall, which the copies kept
    /// [`FALLBACK_WALL_SIGMAS`] off offer where the full margin has no room.
    pub fn exact_plus(s: &PlanSettings) -> Self {
        let n = s.uncertainty;
        Model {
            clearance: s.clearance,
            margins_for: n,
            picks: s.picks,
            wall: if n.is_exact() {
                0.0
            } else {
                Margins::default().wall + MARGIN_SIGMAS * n.actuation
            },
            ..Self::exact()
        }
    }

    /// A plan that works in the exact world is a goal, not a fallback,
    /// when this share of particles is at the goal with the clearance and
    /// its pushes keep this far off the walls: the one rule of every PHIS
    /// goal test. Within a micrometre: the margin copies are built to it
    /// exactly.
    pub fn confident(&self, share: f64, wall: f64) -> bool {
        share >= self.confidence && wall >= self.wall - 1e-6
    }

    /// The least wall clearance (m) of the arm at any in-shelf waypoint of
    /// `actions`, capped at [`Model::wall`]: plans that keep the margin
    /// rank alike, and those that cannot rank by how close they come. 0
    /// for a model without a wall margin.
    pub fn wall_clearance<'a>(
        &self,
        scene: &Scene,
        actions: impl IntoIterator<Item = &'a Action>,
    ) -> f64 {
        if self.wall <= 0.0 {
            return 0.0;
        }
        actions
            .into_iter()
            .map(|a| crate::walls::path_clearance(scene, &a.waypoints, a.heading))
            .fold(self.wall, f64::min)
    }

    /// The candidate pushes from `config`: `set` for an exact model told of
    /// no noise; otherwise the plus set, and its sweeps again kept [`MARGIN_SIGMAS`]
    /// actuation deviations further off the walls, pushed as many pose
    /// deviations further past Π(X), and both; inserted [`LANE_SIGMAS`]
    /// deviations further from the group, alone and with both; and kept
    /// [`FALLBACK_WALL_SIGMAS`] off the walls, where the full margin leaves
    /// a sweep no room. With [`Model::picks`], a pick of each obstacle to
    /// clear that the tool can take besides.
    pub fn candidates(
        &self,
        scene: &Scene,
        config: &Config,
        an: &Analysis,
        set: PrimitiveSet,
    ) -> Vec<Action> {
        let mut out = self.pushes(scene, config, an, set);
        if self.picks {
            out.extend(super::pick_actions(scene, config, an, &self.margins_for));
        }
        out
    }

    /// The pushes of [`Model::candidates`].
    fn pushes(
        &self,
        scene: &Scene,
        config: &Config,
        an: &Analysis,
        set: PrimitiveSet,
    ) -> Vec<Action> {
        let noise = self.margins_for;
        if noise.is_exact() {
            super::candidate_actions(scene, config, an, set)
        } else {
            let base = Margins::default();
            let wall = base.wall + MARGIN_SIGMAS * noise.actuation;
            let overshoot = MARGIN_SIGMAS * noise.pose;
            let lane = LANE_SIGMAS * noise.pose.hypot(noise.actuation);
            // An exact search told of noise keeps its candidates few: it
            // prefers only the copies kept off the walls (they differ from
            // their originals only beside a wall), so it takes those, those
            // again inserted further from the group, and the copies kept
            // less far off for its fallback.
            let [w1, w2] = FALLBACK_WALL_SIGMAS.map(|k| base.wall + k * noise.actuation);
            let copies: &[Margins] = if self.wall > 0.0 {
                &[
                    Margins { wall, ..base },
                    Margins { wall, lane, ..base },
                    Margins { wall: w1, ..base },
                    Margins { wall: w2, ..base },
                ]
            } else {
                &[
                    Margins { wall, ..base },
                    Margins { overshoot, ..base },
                    Margins {
                        wall,
                        overshoot,
                        ..base
                    },
                    Margins { lane, ..base },
                    Margins {
                        wall,
                        overshoot,
                        lane,
                    },
                    Margins { wall: w1, ..base },
                    Margins { wall: w2, ..base },
                ]
            };
            let mut extra = Vec::new();
            for &m in copies {
                if m != base && !extra.contains(&m) {
                    extra.push(m);
                }
            }
            super::robust_candidates(scene, config, an, &extra)
        }
    }

    /// [`Model::candidates`] for a node at `depth`. An exact search told of
    /// noise adds its copies kept off the walls at the root only: the
    /// copies double its branching, and a closed loop, which replans after
    /// every push, starts each push at a root.
    pub fn candidates_at(
        &self,
        depth: usize,
        scene: &Scene,
        config: &Config,
        an: &Analysis,
        set: PrimitiveSet,
    ) -> Vec<Action> {
        let mut out = if self.wall > 0.0 && depth > 0 {
            super::candidate_actions(scene, config, an, set)
        } else {
            self.pushes(scene, config, an, set)
        };
        if self.picks {
            out.extend(super::pick_actions(scene, config, an, &self.margins_for));
        }
        out
    }

    /// The chance that `action`'s arm keeps off the walls under the model's
    /// actuation noise ([`crate::walls::wall_survival`]); 1 for a model
    /// without it, whose particles' nominal paths are judged by the rule.
    pub fn keeps_off_walls(&self, scene: &Scene, action: &Action) -> f64 {
        let sigma = self.noise.actuation;
        if sigma > 0.0 {
            crate::walls::wall_survival(scene, &action.waypoints, action.heading, sigma)
        } else {
            1.0
        }
    }

    /// One particle's push judged by every rule, except that under
    /// actuation noise a wall touch is not: [`Model::keeps_off_walls`]
    /// counts those exactly. A sweep 1 mm off a wall touches it on 42% of
    /// draws of 5 mm, so 16 particles, which rate a plan, say little of
    /// that chance.
    pub fn judge(&self, scene: &Scene, settings: &PlanSettings, out: &Outcome) -> Transition {
        if out.arm_hit_wall && self.noise.actuation > 0.0 {
            let off_the_walls = Outcome {
                arm_hit_wall: false,
                ..out.clone()
            };
            judge(scene, settings, &off_the_walls)
        } else {
            judge(scene, settings, out)
        }
    }

    /// The robust planners' model from the settings. Without noise every
    /// particle would be the nominal, so one is drawn.
    pub fn robust(s: &PlanSettings) -> Self {
        Model {
            particles: if s.uncertainty.is_exact() {
                1
            } else {
                s.robust.particles.max(1)
            },
            noise: s.uncertainty,
            confidence: s.robust.confidence,
            beam: if s.uncertainty.is_exact() {
                usize::MAX
            } else {
                s.robust.beam.max(1)
            },
            clearance: s.clearance,
            margins_for: s.uncertainty,
            wall: 0.0,
            picks: s.picks,
        }
    }
}

/// What a search knows of one configuration: the particles that broke no
/// rule so far, out of those drawn at the root, the nominal that
/// candidate pushes are generated from (the alive particles' mean), and,
/// under noise, the nominal world pushed without noise.
#[derive(Clone, Debug)]
pub(crate) struct Belief {
    pub alive: Vec<Config>,
    /// The physics of each alive particle's world, in `alive`'s order.
    pub physics: Vec<PhysicsDraw>,
    pub drawn: usize,
    pub nominal: Config,
    pub exact: Exact,
}

/// The scene's own poses pushed by the same pushes with no noise, beside
/// the particles of a model with noise: the world the plan is executed in
/// when the poses are right, in which a plan must work (as PHIM's must).
/// It is not a particle: it counts in no share.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Exact {
    /// A model without noise, whose one particle is that world.
    Untracked,
    /// No push has broken a rule there; its configuration now.
    Alive(Config),
    /// A push broke a rule there.
    Failed,
}

/// The seeds of a planner's own draws: the Particles stream, never the
/// executor's.
pub(crate) fn particle_seeds(scene: &Scene, s: &PlanSettings, planner: &str) -> NoiseSeeds {
    NoiseSeeds::new(s.seed, &scene.name, planner)
}

impl Belief {
    /// The root: the scene's nominal poses and `model.particles` draws
    /// around them (particle draw 0 of `seeds`).
    pub fn root(scene: &Scene, model: &Model, seeds: &NoiseSeeds) -> Self {
        let nominal = scene.config();
        let mut rng = seeds.rng(Stream::Particles, 0);
        let (alive, physics) = (0..model.particles)
            .map(|_| model.noise.sample_world(scene, &nominal, &mut rng))
            .unzip();
        let exact = if model.noise.is_exact() {
            Exact::Untracked
        } else {
            Exact::Alive(nominal.clone())
        };
        Belief {
            alive,
            physics,
            drawn: model.particles,
            nominal,
            exact,
        }
    }

    /// The particles `alive`, in worlds of `physics`, of the `drawn` at the
    /// root, and the exact world; the nominal is their mean, or
    /// `none_alive` without any.
    pub fn from_worlds(
        alive: Vec<Config>,
        physics: Vec<PhysicsDraw>,
        drawn: usize,
        exact: Exact,
        none_alive: Config,
    ) -> Self {
        debug_assert_eq!(alive.len(), physics.len());
        let nominal = if alive.is_empty() {
            none_alive
        } else {
            mean(&alive)
        };
        Belief {
            alive,
            physics,
            drawn,
            nominal,
            exact,
        }
    }

    /// The exact world's configuration while no rule is broken there.
    fn exact_config(&self) -> Option<&Config> {
        match &self.exact {
            Exact::Alive(c) => Some(c),
            _ => None,
        }
    }

    /// The plan so far works in the exact world: Π(X) empty by the rule and
    /// a clear reach there (always, for a model without noise).
    pub fn exact_at_goal(&self, scene: &Scene) -> bool {
        match &self.exact {
            Exact::Untracked => true,
            Exact::Alive(c) => is_goal_with(scene, c, 0.0),
            Exact::Failed => false,
        }
    }

    /// No push so far broke a rule in the exact world.
    pub fn exact_alive(&self) -> bool {
        !matches!(self.exact, Exact::Failed)
    }

    /// Share of the drawn particles still alive: no descendant can reach
    /// the goal on more.
    pub fn alive_share(&self) -> f64 {
        self.alive.len() as f64 / self.drawn as f64
    }

    /// What a robust planner pushes from this belief, and whether it is
    /// clearing: the nominal's blockers, or, with those gone and noise to
    /// plan against, the obstacles in Π(X) on any alive particle and those
    /// within `model`'s clearance of the nominal's Π(X). The particles, not
    /// a fixed margin alone, say what is too close.
    pub fn analysis(
        &self,
        scene: &Scene,
        params: &crate::analysis::TopologyParams,
        model: &Model,
    ) -> (Analysis, bool) {
        let an = Analysis::new(scene, &self.nominal, params);
        if !an.blockers.is_empty() || model.noise.is_exact() {
            return (an, false);
        }
        let mut blockers = path_region_with(scene, &self.nominal, model.clearance).obstacles;
        blockers.extend(
            self.alive
                .iter()
                .flat_map(|c| path_region(scene, c).obstacles),
        );
        blockers.sort_unstable();
        blockers.dedup();
        (
            Analysis::clearing(scene, &self.nominal, params, blockers),
            true,
        )
    }

    /// Share of the drawn particles with an empty Π(X), widened by
    /// `clearance`, and a clear reach.
    pub fn goal_share(&self, scene: &Scene, clearance: f64) -> f64 {
        let n = self
            .alive
            .iter()
            .filter(|c| is_goal_with(scene, c, clearance))
            .count();
        n as f64 / self.drawn as f64
    }

    /// Mean over the alive particles of [obstacles in Π(X), obstacles in
    /// Π(X) widened by `clearance`, reach blockers]: compared in that
    /// order, a push that clears the rule's region counts before one that
    /// clears its margin.
    pub fn progress(&self, scene: &Scene, clearance: f64) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for c in &self.alive {
            let rule = path_region(scene, c).obstacles.len() as f64;
            sum[0] += rule;
            sum[1] += if clearance > 0.0 {
                path_region_with(scene, c, clearance).obstacles.len() as f64
            } else {
                rule
            };
            sum[2] += crate::reach::reach_blockers(scene, c).len() as f64;
        }
        let n = self.alive.len().max(1) as f64;
        sum.map(|v| v / n)
    }

    /// `action`'s waypoints as each alive particle's arm executes them,
    /// then as planned, for the exact world while it is tracked and alive.
    pub fn paths(
        &self,
        action: &Action,
        noise: &Uncertainty,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Vec<DVec2>> {
        let mut paths: Vec<Vec<DVec2>> = self
            .alive
            .iter()
            .map(|_| noise.sample_path(&action.waypoints, rng))
            .collect();
        if self.exact_config().is_some() {
            paths.push(action.waypoints.clone());
        }
        paths
    }

    /// One job per alive particle, on its own path in its own world, then
    /// the exact world's (nominal physics).
    pub fn jobs<'a>(
        &'a self,
        scene: &'a Scene,
        action: &Action,
        paths: &'a [Vec<DVec2>],
    ) -> impl Iterator<Item = Job<'a>> {
        debug_assert_eq!(self.alive.len(), self.physics.len());
        let heading = action.heading;
        let grasp = action.grasp;
        let exact = self.exact_config();
        let starts = self.alive.iter().chain(exact);
        let physics = (self.physics.iter().copied()).chain(exact.map(|_| PhysicsDraw::NOMINAL));
        starts
            .zip(physics)
            .zip(paths)
            .map(move |((start, physics), path)| Job {
                scene,
                start,
                path,
                heading,
                physics,
                grasp,
            })
    }

    /// The belief after a push with these outcomes (one per alive particle,
    /// in order, then the exact world's): a particle on which it broke a
    /// rule dies. `None` when none is left, or when nothing moved on any (a
    /// failure in the paper's sense); the reasons go to `rejected`.
    pub fn after(
        &self,
        scene: &Scene,
        settings: &PlanSettings,
        outcomes: &[Outcome],
        rejected: &mut Rejections,
    ) -> Option<Belief> {
        let mut alive = Vec::with_capacity(outcomes.len());
        let mut physics = Vec::with_capacity(outcomes.len());
        let mut moved = false;
        let exact = match (self.exact_config(), outcomes.get(self.alive.len())) {
            (Some(c), Some(out)) => match judge(scene, settings, out) {
                Transition::Moved(next) => Exact::Alive(next),
                Transition::Unchanged => Exact::Alive(c.clone()),
                Transition::Failed(_) => Exact::Failed,
            },
            (Some(_), None) => Exact::Failed,
            (None, _) => self.exact.clone(),
        };
        for ((c, world), out) in self.alive.iter().zip(&self.physics).zip(outcomes) {
            match judge(scene, settings, out) {
                Transition::Moved(next) => {
                    moved = true;
                    alive.push(next);
                    physics.push(*world);
                }
                Transition::Unchanged => {
                    alive.push(c.clone());
                    physics.push(*world);
                }
                failed => {
                    note(rejected, failed);
                }
            }
        }
        if alive.is_empty() {
            return None;
        }
        if !moved {
            note(rejected, Transition::Unchanged);
            return None;
        }
        Some(Belief {
            nominal: mean(&alive),
            alive,
            physics,
            drawn: self.drawn,
            exact,
        })
    }
}

/// The per-disc mean of some configurations.
fn mean(cs: &[Config]) -> Config {
    let n = cs.len() as f64;
    let mut m = cs[0].clone();
    m.target = cs.iter().map(|c| c.target).sum::<DVec2>() / n;
    let present: Vec<usize> = cs[0].present().map(|(i, _)| i).collect();
    for i in present {
        m.obstacles[i] = cs.iter().map(|c| c.obstacles[i]).sum::<DVec2>() / n;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::TopologyParams;
    use crate::scene::toy_scene;

    /// The insertion lanes (waypoint 1's y) of a model's candidates.
    fn lanes(model: &Model, s: &Scene) -> Vec<f64> {
        let c = s.config();
        let an = Analysis::new(s, &c, &TopologyParams::default());
        let mut y: Vec<f64> = model
            .candidates(s, &c, &an, PrimitiveSet::Plus)
            .iter()
            .map(|a| a.waypoints[1].y)
            .collect();
        y.sort_by(f64::total_cmp);
        y.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        y
    }

    #[test]
    fn under_noise_the_exact_world_follows_the_planned_path_beside_the_particles() {
        let s = toy_scene([0.5, 0.3], &[[0.2, 0.32]]);
        let c = s.config();
        let an = Analysis::new(&s, &c, &TopologyParams::default());
        let told = PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
            robust: crate::planner::RobustParams {
                particles: 4,
                ..Default::default()
            },
            ..PlanSettings::default()
        };
        let seeds = particle_seeds(&s, &told, "rphis");
        for (settings, tracked) in [(told, true), (PlanSettings::default(), false)] {
            let model = Model::robust(&settings);
            let b = Belief::root(&s, &model, &seeds);
            let a = &model.candidates(&s, &c, &an, PrimitiveSet::Plus)[0];
            let mut rng = seeds.rng(Stream::Particles, 1);
            let paths = b.paths(a, &model.noise, &mut rng);
            assert_eq!(paths.len(), model.particles + usize::from(tracked));
            assert_eq!(b.jobs(&s, a, &paths).count(), paths.len());
            if tracked {
                assert_eq!(paths.last(), Some(&a.waypoints));
                assert!(paths[..model.particles].iter().all(|p| p != &a.waypoints));
                assert_eq!(b.exact, Exact::Alive(c.clone()));
            } else {
                assert_eq!(b.exact, Exact::Untracked);
            }
        }
    }

    #[test]
    fn under_model_noise_each_particle_pushes_in_its_own_world_and_keeps_it() {
        let s = toy_scene([0.5, 0.3], &[[0.2, 0.32]]);
        let c = s.config();
        let an = Analysis::new(&s, &c, &TopologyParams::default());
        let settings = PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005)
                .unwrap()
                .with_model(0.25)
                .unwrap(),
            robust: crate::planner::RobustParams {
                particles: 8,
                ..Default::default()
            },
            ..PlanSettings::default()
        };
        let seeds = particle_seeds(&s, &settings, "rphis");
        let model = Model::robust(&settings);
        let b = Belief::root(&s, &model, &seeds);
        assert_eq!(b.physics.len(), b.alive.len());
        assert!(b.physics.iter().all(|p| *p != PhysicsDraw::NOMINAL));
        assert!(b.physics.windows(2).all(|w| w[0] != w[1]));
        let a = &model.candidates(&s, &c, &an, PrimitiveSet::Plus)[0];
        let paths = b.paths(a, &model.noise, &mut seeds.rng(Stream::Particles, 1));
        let jobs: Vec<Job> = b.jobs(&s, a, &paths).collect();
        let worlds: Vec<PhysicsDraw> = jobs.iter().map(|j| j.physics).collect();
        // The particles' worlds, then the exact world's nominal one.
        assert_eq!(worlds[..8], b.physics[..]);
        assert_eq!(worlds[8], PhysicsDraw::NOMINAL);
        // A particle whose push breaks a rule dies with its world: the
        // survivors keep theirs, in order.
        use crate::sim::Simulator;
        let mut outs = crate::sim::RapierSim::default().run(&jobs).unwrap();
        outs[2].left_shelf = true;
        let mut rejected = Rejections::default();
        let next = b
            .after(&s, &settings, &outs, &mut rejected)
            .expect("the push moves the obstacle");
        let mut kept = b.physics.clone();
        kept.remove(2);
        assert_eq!(next.physics, kept);
        assert_eq!(next.alive.len(), 7);
    }

    #[test]
    fn told_of_noise_the_models_also_insert_further_from_the_group() {
        let s = toy_scene([0.5, 0.3], &[[0.2, 0.32]]);
        let told = PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
            ..PlanSettings::default()
        };
        // 1.5 deviations of the relative offset, as README documents.
        let shift = 1.5 * 0.005_f64.hypot(0.005);
        for model in [Model::exact_plus(&told), Model::robust(&told)] {
            let y = lanes(&model, &s);
            // The group sits above the centre line: the paper lane is below
            // it at 0.245 (tests/push.rs), the copies' lane `shift` lower.
            assert!(y.iter().any(|&v| (v - 0.245).abs() < 1e-9), "{y:?}");
            assert!(
                y.iter().any(|&v| (v - (0.245 - shift)).abs() < 1e-9),
                "{y:?}"
            );
        }
        let blind = lanes(&Model::exact_plus(&PlanSettings::default()), &s);
        assert!(blind.iter().all(|&v| v > 0.245 - 1e-9), "{blind:?}");
    }

    #[test]
    fn told_of_noise_every_model_keeps_sweeps_one_and_two_deviations_off_the_walls() {
        // A shelf so narrow that a sweep has no room for 3 σ_a off the wall
        // it heads for: the copies kept less far off differ from it.
        let mut s = toy_scene([0.5, 0.15], &[[0.2, 0.16]]);
        s.shelf.width = 0.3;
        let c = s.config();
        let an = Analysis::new(&s, &c, &TopologyParams::default());
        let told = PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
            ..PlanSettings::default()
        };
        let base = Margins::default().wall;
        for model in [Model::exact_plus(&told), Model::robust(&told)] {
            let kept: Vec<f64> = model
                .candidates(&s, &c, &an, PrimitiveSet::Plus)
                .iter()
                .map(|a| crate::walls::path_clearance(&s, &a.waypoints, a.heading))
                .collect();
            for k in FALLBACK_WALL_SIGMAS {
                let want = base + k * 0.005;
                assert!(
                    kept.iter().any(|&v| (v - want).abs() < 1e-6),
                    "no sweep {want} m off the walls: {kept:?}"
                );
            }
        }
    }
}
