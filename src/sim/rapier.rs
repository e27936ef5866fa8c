use std::time::Instant;

use glam::{DVec2, Vec2};
use rapier2d::prelude::*;
use rayon::prelude::*;

use super::{
    Approach, BackendInfo, Job, Outcome, PathSampler, PhysicsParams, config_from_discs, disc_slot,
    present_discs,
};
use crate::error::Result;
use crate::scene::{Config, Scene};
use crate::walls::{arm_length, outside_x};

/// Wall thickness in the physics world (m).
const WALL: f32 = 0.05;
/// Discs slower than this are at rest (m/s).
const REST_SPEED: f32 = 1e-4;

/// The 2D physics: rapier2d with dynamic discs, Coulomb floor friction and a
/// kinematic capsule arm, one world per job, jobs spread with rayon. A push
/// whose contact depth passes `jam_depth` has jammed and stops there.
///
/// Discs spin, slowed by the floor's friction torque, unless
/// [`PhysicsParams::disc_spin`] is off. A cylinder pushed alone at mid-height cannot roll along the arm: the
/// contact's friction torque, at most μ_c·N·r, stays below the floor's,
/// (2/3)·μ_f·m·g·r, with N about μ_f·m·g; so it sticks to the tip inside the
/// friction cone and slides off it outside, spinning or not. In a group,
/// cylinders roll on each other, as the 3D evaluator's do; how close each
/// choice ends to the 3D evaluator is measured by `cargo bench --bench
/// model_gap` (BENCHMARKS.md, "The 2D models against the 3D evaluator").
#[derive(Clone, Debug, Default)]
pub struct RapierSim {
    /// Physical constants.
    pub params: PhysicsParams,
}

impl RapierSim {
    /// A simulator with `params`.
    pub fn new(params: PhysicsParams) -> Self {
        RapierSim { params }
    }

    /// One rollout in a fresh world.
    pub fn rollout(&self, job: &Job) -> Outcome {
        // Without a deadline the rollout always finishes.
        self.rollout_until(job, None)
            .unwrap_or_else(|| Outcome::from_states(job, job.start.clone(), 0))
    }

    /// One rollout, abandoned (`None`) once `deadline` passes: a push across
    /// a large scene can take longer than a whole time limit.
    pub fn rollout_until(&self, job: &Job, deadline: Option<Instant>) -> Option<Outcome> {
        self.rollout_with(job, deadline, true)
    }

    /// [`RapierSim::rollout_until`], stepping the arm's contact-free
    /// approach ([`Approach`]) too unless `skip_approach`.
    fn rollout_with(
        &self,
        job: &Job,
        deadline: Option<Instant>,
        skip_approach: bool,
    ) -> Option<Outcome> {
        let late = || deadline.is_some_and(|d| Instant::now() >= d);
        // Building a world of thousands of discs takes milliseconds: a
        // batch queued past the deadline must not start one.
        if late() {
            return None;
        }
        let step = job.scene.arm.speed * self.params.dt;
        let mut tips = PathSampler::new(job.path, step, outside_x(job.scene));
        // rapier puts a body that has not moved for its sleep time to sleep,
        // so after a long approach every cylinder meets the arm asleep: a
        // world that starts them asleep need not step that approach (two
        // steps to spare).
        // A pick's grasp is met on the way in; its steps are all taken.
        let skipped = if skip_approach && job.grasp.is_none() {
            let asleep = RigidBodyActivation::default_time_until_sleep() as f64;
            let sleep_steps = (asleep / self.params.dt).ceil() as usize + 2;
            Approach::new(job, step).steps_to_skip(tips.clone(), sleep_steps)
        } else {
            0
        };
        let mut world = World::new(job, &job.physics.apply(&self.params), skipped > 0);
        let first = match skipped {
            0 => tips.start(),
            n => tips.by_ref().take(n).last(),
        };
        if let Some(p) = first {
            world.place_arm(p);
        }
        let mut substeps = skipped as u64;
        let jam = self.params.jam_depth as f32;
        let mut jammed = false;
        let mut grasp = job.grasp;
        while let Some(tip) = tips.next() {
            world.step(tip);
            substeps += 1;
            if late() {
                return None;
            }
            if world.deepest_contact() > jam {
                jammed = true;
                break;
            }
            if let Some(g) = grasp.filter(|g| tips.segment() >= g.at) {
                grasp = None;
                world.try_grasp(job, g, tip);
            }
        }
        let settle_steps = (self.params.settle_time / self.params.dt).ceil() as u64;
        let last = job.path.last().copied().unwrap_or(DVec2::ZERO);
        for _ in 0..settle_steps {
            if jammed || world.at_rest() {
                break;
            }
            world.step(last);
            substeps += 1;
            if late() {
                return None;
            }
        }
        let held = world.held.map(|(_, offset)| offset);
        Some(Outcome {
            jammed,
            executed_substeps: substeps - skipped as u64,
            ..Outcome::from_run(job, world.config(job.start), substeps, held)
        })
    }
}

impl super::Simulator for RapierSim {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            kind: crate::sim::BackendKind::Cpu,
            adapter: format!("rapier2d on {} threads", rayon::current_num_threads()),
            reason: String::new(),
        }
    }

    fn run(&self, jobs: &[Job]) -> Result<Vec<Outcome>> {
        Ok(jobs.par_iter().map(|j| self.rollout(j)).collect())
    }

    fn run_within(&self, jobs: &[Job], deadline: Instant) -> Result<Vec<Option<Outcome>>> {
        Ok(jobs
            .par_iter()
            .map(|j| {
                (Instant::now() < deadline)
                    .then(|| self.rollout_until(j, Some(deadline)))
                    .flatten()
            })
            .collect())
    }
}

fn v2(p: DVec2) -> Vector {
    Vec2::new(p.x as f32, p.y as f32)
}

/// One job's physics world.
struct World {
    world: PhysicsWorld,
    discs: Vec<RigidBodyHandle>,
    arm: RigidBodyHandle,
    slow_down: f32,
    /// The floor's spin deceleration per step (rad/s), 0 for discs that
    /// cannot spin.
    spin_down: f32,
    /// The disc a pick holds, and its offset from the tip.
    held: Option<(usize, DVec2)>,
}

impl World {
    fn new(job: &Job, p: &PhysicsParams, asleep: bool) -> Self {
        let s: &Scene = job.scene;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = p.dt as f32;
        // Objects are centimetres across: scale rapier's tolerances to them.
        world.integration_parameters.length_unit = 0.1;
        // A recycled pair keeps its contact depths for up to 5 mm of drift;
        // jams are read from those depths, so every pair is updated each step.
        world.integration_parameters.contact_recycling = false;
        add_walls(&mut world, s, p);
        let r = s.object_radius as f32;
        let density = p.disc_mass as f32 / (std::f32::consts::PI * r * r);
        let mut discs = Vec::with_capacity(job.start.obstacles.len() + 1);
        for c in present_discs(job.start) {
            let body = RigidBodyBuilder::dynamic()
                .translation(v2(c))
                .sleeping(asleep);
            let body = if p.disc_spin {
                body
            } else {
                body.lock_rotations()
            };
            let collider = ColliderBuilder::ball(r)
                .density(density)
                .friction(p.contact_friction as f32)
                .restitution(0.0);
            discs.push(world.insert(body, collider).0);
        }
        let tail = v2(-job.heading * arm_length(s));
        let arm_body = RigidBodyBuilder::kinematic_position_based();
        let arm_shape =
            ColliderBuilder::capsule_from_endpoints(tail, Vector::ZERO, s.arm.radius as f32)
                .friction(p.contact_friction as f32);
        let arm = world.insert(arm_body, arm_shape).0;
        World {
            world,
            discs,
            arm,
            slow_down: (p.floor_friction * p.gravity * p.dt) as f32,
            // Torque k·μ·m·g·r over the inertia m·r²/2.
            spin_down: if p.disc_spin {
                (2.0 * p.spin_friction * p.floor_friction * p.gravity * p.dt / s.object_radius)
                    as f32
            } else {
                0.0
            },
            held: None,
        }
    }

    /// Closes a pick's tool with the tip at `tip`: the cylinder it takes
    /// becomes a kinematic body that goes with the arm.
    fn try_grasp(&mut self, job: &Job, g: super::Grasp, tip: DVec2) {
        let Some(slot) = disc_slot(job.start, g.object) else {
            return;
        };
        let Some(b) = self.world.bodies.get_mut(self.discs[slot]) else {
            return;
        };
        let t = b.translation();
        let c = DVec2::new(t.x as f64, t.y as f64);
        if g.captures(job.scene, tip, job.heading, c) {
            b.set_body_type(RigidBodyType::KinematicPositionBased, true);
            b.set_linvel(Vector::ZERO, false);
            self.held = Some((slot, c - tip));
        }
    }

    fn place_arm(&mut self, tip: DVec2) {
        if let Some(b) = self.world.bodies.get_mut(self.arm) {
            b.set_translation(v2(tip), true);
        }
    }

    /// Floor friction as a Coulomb impulse on each disc, then one rapier step.
    fn step(&mut self, tip: DVec2) {
        for &h in &self.discs {
            if let Some(b) = self.world.bodies.get_mut(h) {
                let v = b.linvel();
                let speed = v.length();
                if speed > 0.0 {
                    let keep = (speed - self.slow_down).max(0.0) / speed;
                    b.set_linvel(v * keep, false);
                }
                let w = b.angvel();
                if w != 0.0 {
                    b.set_angvel(w.signum() * (w.abs() - self.spin_down).max(0.0), false);
                }
            }
        }
        if let Some(b) = self.world.bodies.get_mut(self.arm) {
            b.set_next_kinematic_translation(v2(tip));
        }
        if let Some((slot, offset)) = self.held
            && let Some(b) = self.world.bodies.get_mut(self.discs[slot])
        {
            b.set_next_kinematic_translation(v2(tip + offset));
        }
        self.world.step();
    }

    fn at_rest(&self) -> bool {
        // A spin-down step coarser than the rest speed stops a disc in one step.
        let spin = REST_SPEED.max(self.spin_down);
        self.discs.iter().all(|&h| {
            self.world
                .bodies
                .get(h)
                .is_none_or(|b| b.linvel().length() < REST_SPEED && b.angvel().abs() < spin)
        })
    }

    /// The deepest penetration among the contacts of the last step (m).
    fn deepest_contact(&self) -> f32 {
        self.world
            .contact_pairs()
            .filter_map(|pair| pair.find_deepest_contact())
            .map(|(_, c)| -c.dist)
            .fold(0.0, f32::max)
    }

    fn config(&self, start: &Config) -> Config {
        let pos = |h: &RigidBodyHandle| {
            self.world.bodies.get(*h).map_or(DVec2::NAN, |b| {
                let t = b.translation();
                DVec2::new(t.x as f64, t.y as f64)
            })
        };
        config_from_discs(start, self.discs.iter().map(pos))
    }
}

/// Static S, N and back walls, flush with the shelf's inner faces; the open
/// edge (x < 0) has none.
fn add_walls(world: &mut PhysicsWorld, s: &Scene, p: &PhysicsParams) {
    let (d, w) = (s.shelf.depth as f32, s.shelf.width as f32);
    let walls = [
        (
            Vec2::new(d / 2.0 + WALL, -WALL),
            Vec2::new(d / 2.0 + WALL, WALL),
        ),
        (
            Vec2::new(d / 2.0 + WALL, w + WALL),
            Vec2::new(d / 2.0 + WALL, WALL),
        ),
        (
            Vec2::new(d + WALL, w / 2.0),
            Vec2::new(WALL, w / 2.0 + 2.0 * WALL),
        ),
    ];
    for (centre, half) in walls {
        let body = RigidBodyBuilder::fixed().translation(centre);
        let collider = ColliderBuilder::cuboid(half.x, half.y).friction(p.contact_friction as f32);
        world.insert(body, collider);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{Analysis, TopologyParams};
    use crate::planner::{PrimitiveSet, candidate_actions};
    use crate::scene::{load_scene, scene_files, toy_scene};

    /// The papallas scenes, and toy shelves with cylinders just inside the
    /// open edge, which the arm reaches in fewer steps than the cylinders
    /// take to fall asleep.
    fn scenes() -> Vec<Scene> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/papallas");
        let files = scene_files(&[dir]).expect("papallas scenes");
        let mut all: Vec<Scene> = files
            .iter()
            .map(|f| load_scene(f).expect("a papallas scene"))
            .collect();
        for y in [0.2, 0.3, 0.4] {
            all.push(toy_scene(
                [0.45, 0.3],
                &[[0.04, y], [0.1, y + 0.02], [0.2, 0.3], [0.3, 0.25]],
            ));
        }
        all
    }

    /// Two levels of pushes on every scene of [`scenes`], each rolled out
    /// with and without the approach skipped: the second level starts from
    /// cylinders a push has packed together, as a search's deeper nodes do.
    #[test]
    fn skipping_the_contact_free_approach_changes_no_outcome() {
        let sim = RapierSim::default();
        let (mut pushes, mut skipped) = (0, 0);
        for s in scenes() {
            let file = &s.name;
            let mut starts = vec![s.config()];
            for depth in 0..2 {
                let mut next = Vec::new();
                for c in &starts {
                    let an = Analysis::new(&s, c, &TopologyParams::default());
                    for a in candidate_actions(&s, c, &an, PrimitiveSet::Plus) {
                        let job = a.job(&s, c);
                        let fast = sim.rollout_with(&job, None, true).expect("no deadline");
                        let full = sim.rollout_with(&job, None, false).expect("no deadline");
                        assert_eq!(fast.substeps, full.substeps);
                        assert_eq!((fast.jammed, &fast.moved), (full.jammed, &full.moved));
                        let apart = fast.end.furthest_from(&full.end);
                        assert!(apart < 1e-5, "{file:?} depth {depth}: {apart} m apart");
                        pushes += 1;
                        skipped += full.executed_substeps - fast.executed_substeps;
                        if depth == 0 && !full.jammed {
                            next.push(full.end.clone());
                        }
                    }
                }
                starts = next;
            }
        }
        assert!(
            pushes > 100 && skipped > 0,
            "{pushes} pushes, {skipped} skipped"
        );
    }
}
