//! The 3D evaluator: the reference physics that judges executed plans.
//!
//! rapier3d with upright cylinders of the scene's radius, height and mass on
//! a floor with Coulomb friction that ends at the open edge (a cylinder
//! pushed past it falls), the S, N and back walls as boxes, and the arm as a
//! horizontal kinematic capsule at `arm.push_height` that follows the tip
//! waypoints at `arm.speed`. The arm is force-limited, as a compliant robot
//! is: when its contact force, averaged over `PhysicsParams::force_window`
//! ([`ArmForce`]), passes `arm.max_force` it stalls, backs off 1 cm,
//! retracts out of the shelf, and the push is judged from there. Its step is
//! `PhysicsParams::eval_dt`, not the 2D backends' `dt`.
//!
//! The world is y-up: shelf (x, y) at height z is world (x, z, y), so
//! rapier's cylinders, whose axis is y, stand upright.

use glam::{DVec2, Quat, Vec3};
use rapier3d::prelude::*;
use rayon::prelude::*;

use super::{
    ArmForce, BackendInfo, Grasp, Job, Outcome, PathSampler, PhysicsParams, config_from_discs,
    disc_slot, present_discs,
};
use crate::error::Result;
use crate::scene::{Config, Scene};
use crate::walls::{arm_length, outside_x};

/// Wall and floor thickness (m).
const SLAB: f32 = 0.05;
/// A cylinder tilted further than this has toppled (rad).
pub const TOPPLE_ANGLE: f64 = std::f64::consts::PI / 6.0;
/// How far a stalled arm backs off before it retracts (m).
pub const BACK_OFF: f64 = 0.01;
/// How far a pick lifts its cylinder off the floor (m).
const LIFT: f32 = 0.002;
/// Bodies slower than this are at rest (m/s, rad/s).
const REST_SPEED: f32 = 1e-3;
/// How often an observed rollout reports the bodies (frames per simulated
/// second): a viewer's rate, a tenth of the step's.
pub const FRAME_RATE: f64 = 30.0;

/// A cylinder's pose in the shelf frame (z up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose3 {
    /// The obstacle's scene index (`None`: the target).
    pub obstacle: Option<usize>,
    /// Its centre (m).
    pub centre: [f32; 3],
    /// Its rotation from upright, a unit quaternion (x, y, z, w).
    pub rotation: [f32; 4],
}

/// The bodies of a 3D rollout at one instant, in the shelf frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame3 {
    /// Time since the push began (s).
    pub t: f64,
    /// Every cylinder on or off the shelf.
    pub cylinders: Vec<Pose3>,
    /// The arm's tip (m) and its height.
    pub tip: DVec2,
    /// The arm capsule axis' height (m).
    pub tip_z: f64,
    /// The arm link's direction into the shelf.
    pub heading: DVec2,
    /// The obstacle the tool holds.
    pub held: Option<usize>,
}

/// The 3D evaluator, one world per rollout.
#[derive(Clone, Debug, Default)]
pub struct Rapier3dSim {
    /// Physical constants (mass, frictions, gravity, time step, settling).
    pub params: PhysicsParams,
}

impl Rapier3dSim {
    /// An evaluator with `params`.
    pub fn new(params: PhysicsParams) -> Self {
        Rapier3dSim { params }
    }

    /// One push in a fresh world.
    pub fn rollout(&self, job: &Job) -> Outcome {
        self.rollout_observed(job, None)
    }

    /// As [`Rapier3dSim::rollout`], handing `frame` the bodies at
    /// [`FRAME_RATE`] (and at the push's start and end) for a recording.
    pub fn rollout_observed(
        &self,
        job: &Job,
        mut frame: Option<&mut dyn FnMut(&Frame3)>,
    ) -> Outcome {
        let mut world = World3::new(job, &job.physics.apply(&self.params));
        let dt = self.params.eval_dt;
        let every = ((1.0 / (FRAME_RATE * dt)).round() as u64).max(1);
        let mut substeps = 0u64;
        let mut show = |world: &World3, substeps: u64, last: bool| {
            if let Some(f) = frame.as_mut()
                && (last || substeps.is_multiple_of(every))
            {
                f(&world.frame(job, substeps as f64 * dt));
            }
        };
        let step = job.scene.arm.speed * dt;
        let max_force = job.scene.arm.max_force;
        let mut force = ArmForce::new(self.params.force_window, dt);
        let mut sampler = PathSampler::new(job.path, step, outside_x(job.scene));
        let mut tip = sampler.start().unwrap_or(DVec2::ZERO);
        world.place_arm(tip);
        show(&world, 0, false);
        let mut stalled = false;
        let mut grasp = job.grasp;
        while let Some(next) = sampler.next() {
            let felt = force.push(world.step(next));
            substeps += 1;
            show(&world, substeps, false);
            let moved = next - tip;
            tip = next;
            if felt > max_force {
                stalled = true;
                let (path, out_x) = world.retreat(job, tip, moved);
                for p in PathSampler::new(&path, step, out_x) {
                    world.step(p);
                    substeps += 1;
                    show(&world, substeps, false);
                }
                break;
            }
            if let Some(g) = grasp.filter(|g| sampler.segment() >= g.at) {
                grasp = None;
                world.try_grasp(job, g, tip);
            }
        }
        let settle = (self.params.settle_time / dt).ceil() as u64;
        let rest_tip = world.arm_tip();
        for _ in 0..settle {
            if world.at_rest() {
                break;
            }
            world.step(rest_tip);
            substeps += 1;
            show(&world, substeps, false);
        }
        show(&world, substeps, true);
        let held = world.held.map(|(_, offset)| offset);
        let mut out = Outcome::from_run(job, world.config(job.start), substeps, held);
        if !out.non_finite {
            out.fell = world.any_fell();
            out.toppled = world.any_toppled();
        }
        out.stalled = stalled;
        out
    }
}

impl super::Simulator for Rapier3dSim {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            kind: crate::sim::BackendKind::ThreeD,
            adapter: format!("rapier3d on {} threads", rayon::current_num_threads()),
            reason: String::new(),
        }
    }

    fn run(&self, jobs: &[Job]) -> Result<Vec<Outcome>> {
        Ok(jobs.par_iter().map(|j| self.rollout(j)).collect())
    }
}

/// One rollout's 3D world.
struct World3 {
    world: PhysicsWorld,
    discs: Vec<RigidBodyHandle>,
    arm: RigidBodyHandle,
    arm_collider: ColliderHandle,
    push_height: f32,
    heading: DVec2,
    /// The cylinder a pick holds and its offset from the tip.
    held: Option<(usize, DVec2)>,
    /// The height of a held cylinder's centre: just off the floor.
    lift: f32,
}

fn w3(p: DVec2, z: f32) -> Vec3 {
    Vec3::new(p.x as f32, z, p.y as f32)
}

impl World3 {
    fn new(job: &Job, p: &PhysicsParams) -> Self {
        let s: &Scene = job.scene;
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, -p.gravity as f32, 0.0);
        world.integration_parameters.dt = p.eval_dt as f32;
        world.integration_parameters.length_unit = 0.1;
        // One Coulomb constraint per contact point, not rapier's default
        // of one per manifold plus a "twist" constraint that stops the
        // bodies turning about the contact normal: on the floor that locks
        // a cylinder's spin, so in a group it cannot roll on its
        // neighbours or off the arm's tip, and that alone made group pushes
        // part from other engines (docs/physics.md, "Friction").
        world.integration_parameters.friction_model = FrictionModel::Coulomb;
        add_shelf(&mut world, s, p);
        let (r, h) = (s.object_radius as f32, s.object_height as f32);
        let density = p.disc_mass as f32 / (std::f32::consts::PI * r * r * h);
        let mut discs = Vec::with_capacity(job.start.obstacles.len() + 1);
        for c in present_discs(job.start) {
            let body = RigidBodyBuilder::dynamic().translation(w3(c, h / 2.0));
            let collider = ColliderBuilder::cylinder(h / 2.0, r)
                .density(density)
                .friction(p.contact_friction as f32)
                .restitution(0.0);
            discs.push(world.insert(body, collider).0);
        }
        let push_height = job
            .physics
            .push_height(s.arm.push_height_for(s.object_height), s.object_height)
            as f32;
        let tail = -job.heading * arm_length(s);
        let arm_body = RigidBodyBuilder::kinematic_position_based();
        let arm_shape =
            ColliderBuilder::capsule_from_endpoints(w3(tail, 0.0), Vec3::ZERO, s.arm.radius as f32)
                .friction(p.contact_friction as f32);
        let (arm, arm_collider) = world.insert(arm_body, arm_shape);
        World3 {
            world,
            discs,
            arm,
            arm_collider,
            push_height,
            heading: job.heading,
            held: None,
            lift: h / 2.0 + LIFT,
        }
    }

    /// Closes a pick's tool with the tip at `tip`: the cylinder it takes is
    /// lifted clear of the floor and goes with the arm as a kinematic body.
    fn try_grasp(&mut self, job: &Job, g: Grasp, tip: DVec2) {
        let Some(slot) = disc_slot(job.start, g.object) else {
            return;
        };
        let Some(b) = self.world.bodies.get_mut(self.discs[slot]) else {
            return;
        };
        let t = b.translation();
        let c = DVec2::new(t.x as f64, t.z as f64);
        if g.captures(job.scene, tip, job.heading, c) {
            b.set_body_type(RigidBodyType::KinematicPositionBased, true);
            b.set_linvel(Vec3::ZERO, false);
            b.set_angvel(Vec3::ZERO, false);
            self.held = Some((slot, c - tip));
        }
    }

    /// Where the held cylinder goes with the tip at `tip`: upright, just
    /// off the floor.
    fn move_held(&mut self, tip: DVec2) {
        if let Some((slot, offset)) = self.held
            && let Some(b) = self.world.bodies.get_mut(self.discs[slot])
        {
            let z = b.translation().y.max(self.lift);
            let pose = Pose::from_parts(w3(tip + offset, z), Rotation::IDENTITY);
            b.set_next_kinematic_position(pose);
        }
    }

    fn place_arm(&mut self, tip: DVec2) {
        let at = w3(tip, self.push_height);
        if let Some(b) = self.world.bodies.get_mut(self.arm) {
            b.set_translation(at, true);
        }
    }

    fn arm_tip(&self) -> DVec2 {
        self.world.bodies.get(self.arm).map_or(DVec2::ZERO, |b| {
            let t = b.translation();
            DVec2::new(t.x as f64, t.z as f64)
        })
    }

    /// Moves the arm's tip to `tip` in one step; the arm's contact impulse
    /// over the step (N·s).
    fn step(&mut self, tip: DVec2) -> f64 {
        let at = w3(tip, self.push_height);
        if let Some(b) = self.world.bodies.get_mut(self.arm) {
            b.set_next_kinematic_translation(at);
        }
        self.move_held(tip);
        self.world.step();
        // A held cylinder's contacts are the arm's: it is in the tool.
        let held = (self.held)
            .and_then(|(slot, _)| self.world.bodies.get(self.discs[slot]))
            .and_then(|b| b.colliders().first().copied());
        let impulse: f32 = std::iter::once(self.arm_collider)
            .chain(held)
            .flat_map(|c| self.world.contact_pairs_with(c))
            .map(|pair| pair.total_impulse_magnitude())
            .sum();
        impulse as f64
    }

    /// The stall's path: 1 cm back along the last motion, then out of the
    /// shelf along the arm's own link (to the x it returns).
    fn retreat(&self, job: &Job, tip: DVec2, moved: DVec2) -> ([DVec2; 3], f64) {
        let back = if moved.length() > 0.0 {
            tip - moved.normalize() * BACK_OFF
        } else {
            tip - self.heading * BACK_OFF
        };
        // Holding a cylinder, the arm backs out until the cylinder is out.
        let carried = self.held.map_or(0.0, |(_, off)| {
            off.dot(self.heading).max(0.0) + job.scene.object_radius
        });
        let out_x = outside_x(job.scene) - carried;
        let along = if self.heading.x > 1e-9 {
            ((back.x - out_x) / self.heading.x).max(0.0)
        } else {
            0.0
        };
        ([tip, back, back - self.heading * along], out_x)
    }

    /// The bodies now, in the shelf frame.
    fn frame(&self, job: &Job, t: f64) -> Frame3 {
        // The bodies are `present_discs`: the target, then the obstacles
        // on the shelf.
        let names: Vec<Option<usize>> = std::iter::once(None)
            .chain(job.start.present().map(|(i, _)| Some(i)))
            .collect();
        let cylinders = self
            .discs
            .iter()
            .zip(&names)
            .filter_map(|(h, &obstacle)| {
                let b = self.world.bodies.get(*h)?;
                let t = b.translation();
                Some(Pose3 {
                    obstacle,
                    centre: [t.x, t.z, t.y],
                    rotation: shelf_rotation(*b.rotation()),
                })
            })
            .collect();
        Frame3 {
            t,
            cylinders,
            tip: self.arm_tip(),
            tip_z: self.push_height as f64,
            heading: self.heading,
            held: self
                .held
                .and_then(|(slot, _)| names.get(slot).copied().flatten()),
        }
    }

    fn at_rest(&self) -> bool {
        self.loose().all(|h| {
            self.world.bodies.get(h).is_none_or(|b| {
                b.is_sleeping()
                    || (b.linvel().length() < REST_SPEED && b.angvel().length() < REST_SPEED)
            })
        })
    }

    fn config(&self, start: &Config) -> Config {
        let pos = |h: &RigidBodyHandle| {
            self.world.bodies.get(*h).map_or(DVec2::NAN, |b| {
                let t = b.translation();
                DVec2::new(t.x as f64, t.z as f64)
            })
        };
        config_from_discs(start, self.discs.iter().map(pos))
    }

    /// The cylinders not in the tool.
    fn loose(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        let held = self.held.map(|(slot, _)| slot);
        self.discs
            .iter()
            .enumerate()
            .filter(move |&(k, _)| Some(k) != held)
            .map(|(_, &h)| h)
    }

    /// A cylinder whose centre is below the floor's top has fallen off.
    fn any_fell(&self) -> bool {
        self.loose().any(|h| {
            self.world
                .bodies
                .get(h)
                .is_some_and(|b| b.translation().y < 0.0)
        })
    }

    fn any_toppled(&self) -> bool {
        let min_cos = TOPPLE_ANGLE.cos() as f32;
        self.loose().any(|h| {
            self.world
                .bodies
                .get(h)
                .is_some_and(|b| (*b.rotation() * Vec3::Y).y < min_cos)
        })
    }
}

/// A rotation of the y-up world as one of the z-up shelf frame. The frames
/// differ by swapping y and z, a reflection, so the axis swaps its y and z
/// and the angle turns round.
fn shelf_rotation(q: Quat) -> [f32; 4] {
    [-q.x, -q.z, -q.y, q.w]
}

/// The floor (the shelf's board, ending at the open edge x = 0) and the S, N
/// and back walls, their inner faces on the shelf's bounds.
fn add_shelf(world: &mut PhysicsWorld, s: &Scene, p: &PhysicsParams) {
    let (d, w) = (s.shelf.depth as f32, s.shelf.width as f32);
    let hw = (3.0 * s.object_height as f32).max(0.3) / 2.0;
    let floor = RigidBodyBuilder::fixed().translation(Vec3::new(d / 2.0, -SLAB, w / 2.0));
    let board = ColliderBuilder::cuboid(d / 2.0, SLAB, w / 2.0 + SLAB)
        .friction(p.floor_friction as f32)
        .friction_combine_rule(CoefficientCombineRule::Max);
    world.insert(floor, board);
    let walls = [
        (
            Vec3::new(d / 2.0 + SLAB, hw, -SLAB),
            Vec3::new(d / 2.0 + SLAB, hw, SLAB),
        ),
        (
            Vec3::new(d / 2.0 + SLAB, hw, w + SLAB),
            Vec3::new(d / 2.0 + SLAB, hw, SLAB),
        ),
        (
            Vec3::new(d + SLAB, hw, w / 2.0),
            Vec3::new(SLAB, hw, w / 2.0 + 2.0 * SLAB),
        ),
    ];
    for (centre, half) in walls {
        let body = RigidBodyBuilder::fixed().translation(centre);
        let collider =
            ColliderBuilder::cuboid(half.x, half.y, half.z).friction(p.contact_friction as f32);
        world.insert(body, collider);
    }
}
