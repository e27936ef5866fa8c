//! The exact CPU copy of `shaders/push_sim.wgsl`: the same quasi-static model,
//! in f32, step for step, so the GPU kernel can be tested against it.

use glam::Vec2;
use rayon::prelude::*;

use super::{
    BackendInfo, Job, Outcome, PRESSED, PhysicsParams, config_from_discs, disc_slot, present_discs,
};
use crate::error::Result;
use crate::walls::{arm_length, outside_x};

/// Relaxation stops once no disc moves more than this in a pass (m).
const RELAX_TOL: f32 = 1e-5;
/// Slack on the contact-free distance, so f32 rounding never skips a contact.
const GAP_SLACK: f32 = 1e-6;
/// Most discs (target included) a GPU job holds; the kernel's workgroup array size.
pub const MAX_DISCS: usize = 256;

/// The quasi-static position-based model on the CPU.
#[derive(Clone, Debug, Default)]
pub struct QuasiStaticSim {
    /// `max_step` and `iterations` are used.
    pub params: PhysicsParams,
}

/// Where a rollout goes on from: a kernel job paused at the start of a
/// substep that no dispatch can run, as it alone needs more loops than
/// llvmpipe allows an invocation.
#[derive(Clone, Debug)]
pub struct Resume {
    /// The discs (target first) as that substep began.
    pub discs: Vec<Vec2>,
    /// The path segment it is on (waypoint index of its start).
    pub segment: usize,
    /// The substep of that segment to run next, from 1.
    pub step: u32,
    /// Substeps taken so far, the skipped ones included.
    pub substeps: u64,
    /// Substeps computed so far.
    pub executed: u64,
    /// A pick's held disc (its slot in `discs`) and its offset from the tip.
    pub held: Option<(usize, Vec2)>,
}

#[derive(Clone, Copy)]
struct Geometry {
    r: f32,
    reach: f32,
    depth: f32,
    width: f32,
    heading: Vec2,
    arm_len: f32,
    /// The job's contact friction, for the walls.
    friction: f32,
    /// That friction times [`PhysicsParams::grip`], for the arm's and the
    /// discs' contacts; the friction alone in a jam test's Coulomb round.
    grip: f32,
    centre_slip: f32,
}

impl QuasiStaticSim {
    /// One rollout, exactly as one workgroup of the kernel runs it.
    pub fn rollout(&self, job: &Job) -> Outcome {
        // Without a deadline the rollout always finishes.
        self.rollout_until(job, None)
            .unwrap_or_else(|| Outcome::from_states(job, job.start.clone(), 0))
    }

    /// One rollout, abandoned (`None`) once `deadline` passes: a push across
    /// a large scene can take longer than a whole time limit.
    pub fn rollout_until(
        &self,
        job: &Job,
        deadline: Option<std::time::Instant>,
    ) -> Option<Outcome> {
        self.run(job, None, deadline)
    }

    /// The rest of a rollout the kernel stopped at `from`: the same outcome
    /// as the whole rollout here.
    pub fn resume(&self, job: &Job, from: Resume) -> Outcome {
        self.run(job, Some(from), None)
            .unwrap_or_else(|| Outcome::from_states(job, job.start.clone(), 0))
    }

    fn run(
        &self,
        job: &Job,
        from: Option<Resume>,
        deadline: Option<std::time::Instant>,
    ) -> Option<Outcome> {
        let s = job.scene;
        let friction = job.physics.apply(&self.params).contact_friction as f32;
        let g = Geometry {
            r: s.object_radius as f32,
            // Summed in f32, as the kernel sums them: the f64 sum rounded
            // can be an ulp off (a 2 cm arm and 5 mm discs).
            reach: s.arm.radius as f32 + s.object_radius as f32,
            depth: s.shelf.depth as f32,
            width: s.shelf.width as f32,
            heading: job.heading.as_vec2(),
            arm_len: arm_length(s) as f32,
            friction,
            grip: friction * self.params.grip() as f32,
            centre_slip: self.params.centre_slip() as f32,
        };
        // The grip is how far friction drags a disc that slides on a tipped
        // load; whether a wedge of discs holds against the arm is Coulomb's
        // cone, μ. So a jam test that stalls with the grip relaxes on with μ.
        let coulomb = Geometry {
            grip: friction,
            ..g
        };
        let out_x = outside_x(s) as f32;
        let (mut pos, segment, first_step, mut substeps, mut executed, mut held) = match from {
            Some(r) => (r.discs, r.segment, r.step, r.substeps, r.executed, r.held),
            None => {
                let discs = present_discs(job.start).map(|p| p.as_vec2()).collect();
                (discs, 0, 1, 0, 0, None)
            }
        };
        let grasp = job
            .grasp
            .and_then(|gr| Some((gr, disc_slot(job.start, gr.object)?)));
        let mut corr = vec![Vec2::ZERO; pos.len()];
        let mut start = pos.clone();
        let path: Vec<Vec2> = job.path.iter().map(|p| p.as_vec2()).collect();
        let mut jammed = false;
        'path: for (wi, w) in path.windows(2).enumerate().skip(segment) {
            let (a, b) = (w[0], w[1]);
            let k0 = if wi == segment { first_step } else { 1 };
            if let Some((gr, slot)) = grasp
                && wi == gr.at
                && k0 == 1
                && captures(pos[slot] - a, gr.lateral as f32, gr.gap as f32, &g)
            {
                held = Some((slot, pos[slot] - a));
            }
            let seg = b - a;
            let len = seg.length();
            // A held disc leads the arm: it may be in the shelf, and sweeps
            // new area backing out, so its substeps are all taken.
            let outside = a.x <= out_x + 1e-6 && b.x <= out_x + 1e-6 && held.is_none();
            let backward = seg.dot(g.heading) <= -0.999_999 * len && held.is_none();
            let mut steps = (len / self.params.max_step as f32).ceil() as u32;
            if outside || backward || steps == 0 {
                steps = 1;
            }
            let step_len = len / steps as f32;
            let mut k = k0;
            while k <= steps {
                let tip = a + seg * (k as f32 / steps as f32);
                let tail = tip - g.heading * g.arm_len;
                let motion = seg / steps as f32;
                let arm = Arm {
                    tail,
                    tip,
                    held: held.map(|(slot, off)| (slot, tip + off)),
                };
                substeps += 1;
                executed += 1;
                // A clock read is nothing beside a substep of a big scene.
                if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
                    return None;
                }
                let mut changed = false;
                let mut gap = f32::MAX;
                start.copy_from_slice(&pos);
                if let Some((slot, at)) = arm.held {
                    pos[slot] = at;
                }
                for (i, p) in pos.iter_mut().enumerate() {
                    if arm.holds(i) {
                        continue;
                    }
                    let q = inside_walls(arm.push(*p, *p, motion, &g), *p, &g);
                    changed |= q != *p;
                    gap = gap.min(arm.gap(q, &g).max(0.0));
                    *p = q;
                }
                if !changed && gap > 0.0 {
                    // The kernel's exact skip of contact-free substeps.
                    let free = ((gap - GAP_SLACK).max(0.0) / step_len) as u32;
                    let jump = free.min(steps - k);
                    substeps += jump as u64;
                    k += 1 + jump;
                    continue;
                }
                let mut it = 0;
                let mut before = f32::MAX;
                // Only a stall in the round with μ is a jam.
                let mut by_mu = false;
                loop {
                    let g = if by_mu { &coulomb } else { &g };
                    relax(&pos, &start, &mut corr, &arm, g);
                    let mut moved = false;
                    for (i, ((p, c), s0)) in pos.iter_mut().zip(&corr).zip(&start).enumerate() {
                        if arm.holds(i) {
                            continue;
                        }
                        let q = inside_walls(arm.push(*p + *c, *s0, motion, g), *s0, g);
                        moved |= (q - *p).length() > RELAX_TOL;
                        *p = q;
                    }
                    it += 1;
                    if it < self.params.iterations && moved {
                        continue;
                    }
                    let deepest = (0..pos.len())
                        .filter(|&i| !arm.holds(i))
                        .map(|i| residual(&pos, i, &arm, g))
                        .fold(0.0f32, f32::max);
                    if deepest <= self.params.jam_depth as f32 {
                        break;
                    }
                    if !moved || it >= self.params.jam_iterations || deepest > before - RELAX_TOL {
                        if !by_mu {
                            (by_mu, it, before) = (true, 0, f32::MAX);
                            continue;
                        }
                        jammed = true;
                        break 'path;
                    }
                    before = deepest;
                }
                k += 1;
            }
        }
        let end = config_from_discs(job.start, pos.iter().map(|v| v.as_dvec2()));
        let held = held.map(|(_, off)| off.as_dvec2());
        Some(Outcome {
            executed_substeps: executed,
            jammed,
            ..Outcome::from_run(job, end, substeps, held)
        })
    }
}

/// The arm at one substep: its link, and the disc a pick holds (its slot
/// and centre), which moves with it.
struct Arm {
    tail: Vec2,
    tip: Vec2,
    held: Option<(usize, Vec2)>,
}

impl Arm {
    fn holds(&self, i: usize) -> bool {
        self.held.is_some_and(|(slot, _)| slot == i)
    }

    /// Out of the link, then out of the held disc (the kernel's order).
    fn push(&self, p: Vec2, start: Vec2, motion: Vec2, g: &Geometry) -> Vec2 {
        let p = pushed_by(p, start, self.tail, self.tip, g.reach, motion, g);
        match self.held {
            Some((_, c)) => pushed_by(p, start, c, c, 2.0 * g.r, motion, g),
            None => p,
        }
    }

    /// The distance from a disc centre to the nearer of the arm's surfaces.
    fn gap(&self, p: Vec2, g: &Geometry) -> f32 {
        let arm = surface_gap(p, self.tail, self.tip, g.reach);
        match self.held {
            Some((_, c)) => arm.min(surface_gap(p, c, c, 2.0 * g.r)),
            None => arm,
        }
    }
}

/// Whether the tool takes a disc `d` from the tip ([`super::Grasp::captures`]
/// in f32).
fn captures(d: Vec2, lateral: f32, gap: f32, g: &Geometry) -> bool {
    let along = d.dot(g.heading) - g.reach;
    let across = (d.x * g.heading.y - d.y * g.heading.x).abs();
    across <= lateral && along >= -(PRESSED as f32) && along <= gap
}

/// Jacobi disc–disc corrections, in the kernel's summation order; a held
/// disc is the arm's, and pushes in [`Arm::push`] instead. Friction takes
/// half a pair's slip out of each disc's centre, less the share their spin
/// takes ([`PhysicsParams::centre_slip`]), up to the grip.
fn relax(pos: &[Vec2], start: &[Vec2], corr: &mut [Vec2], arm: &Arm, g: &Geometry) {
    let (r, mu) = (g.r, g.grip);
    for (i, c) in corr.iter_mut().enumerate() {
        let p = pos[i];
        let mut acc = Vec2::ZERO;
        for (q, other) in pos.iter().enumerate() {
            let d = p - *other;
            let l2 = d.dot(d);
            if q != i && !arm.holds(q) && l2 < 4.0 * r * r {
                let l = l2.sqrt();
                if l > 1e-7 {
                    let depth = 2.0 * r - l;
                    let n = d / l;
                    acc += n * (depth * 0.5);
                    let rel = (p - start[i]) - (*other - start[q]);
                    let t = rel - n * rel.dot(n);
                    let tl = t.length();
                    if tl > 1e-9 {
                        acc -= t * (0.5 * (mu * depth / tl).min(g.centre_slip));
                    }
                } else if i < q {
                    acc += Vec2::new(0.0, -r);
                } else {
                    acc += Vec2::new(0.0, r);
                }
            }
        }
        *c = acc;
    }
}

/// How deep disc `i` still is into the arm, a wall or another disc, in the
/// kernel's order of operations.
fn residual(pos: &[Vec2], i: usize, arm: &Arm, g: &Geometry) -> f32 {
    let p = pos[i];
    let mut d = (-surface_gap(p, arm.tail, arm.tip, g.reach)).max(0.0);
    if p.x >= 0.0 {
        d = d.max(
            (g.r - p.y)
                .max(p.y - (g.width - g.r))
                .max(p.x - (g.depth - g.r)),
        );
    }
    for (q, other) in pos.iter().enumerate() {
        if q != i {
            d = d.max(2.0 * g.r - (p - *other).length());
        }
    }
    d
}

fn closest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let ab = b - a;
    let l2 = ab.dot(ab);
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + ab * t
}

/// The distance from a disc centre to a capsule `tail`–`tip` whose
/// surface lies `reach` from its axis (the arm, or a held disc).
fn surface_gap(p: Vec2, tail: Vec2, tip: Vec2, reach: f32) -> f32 {
    (p - closest_on_segment(p, tail, tip)).length() - reach
}

fn out_of(p: Vec2, tail: Vec2, tip: Vec2, reach: f32, g: &Geometry) -> Vec2 {
    let q = closest_on_segment(p, tail, tip);
    let d = p - q;
    let l = d.length();
    if l >= reach {
        p
    } else if l > 1e-7 {
        q + d * (reach / l)
    } else {
        q + Vec2::new(-g.heading.y, g.heading.x) * reach
    }
}

/// Out of a part of the arm along the normal, then Coulomb friction: the
/// disc's centre follows the arm's tangential motion since the substep
/// began (`start`) by the share its spin leaves ([`PhysicsParams::centre_slip`]),
/// up to the grip × depth.
fn pushed_by(
    p: Vec2,
    start: Vec2,
    tail: Vec2,
    tip: Vec2,
    reach: f32,
    motion: Vec2,
    g: &Geometry,
) -> Vec2 {
    let out = out_of(p, tail, tip, reach, g);
    let depth = (out - p).length();
    if depth == 0.0 {
        return p;
    }
    rub(
        out,
        (out - p) / depth,
        depth,
        (out - start) - motion * g.centre_slip,
        g.grip,
    )
}

/// Position-based Coulomb friction at a contact of normal `n` a disc was
/// projected `depth` out of: its slip `rel` loses its tangential part, up
/// to `mu` × depth (`mu` the grip, or the walls' friction).
fn rub(out: Vec2, n: Vec2, depth: f32, rel: Vec2, mu: f32) -> Vec2 {
    let t = rel - n * rel.dot(n);
    let tl = t.length();
    if tl <= 1e-9 {
        return out;
    }
    out - t * ((mu * depth).min(tl) / tl)
}

/// Inside the S, N and back walls (none past the open edge), with the
/// walls' friction against the disc's slide along them since `start`.
fn inside_walls(p: Vec2, start: Vec2, g: &Geometry) -> Vec2 {
    if p.x < 0.0 {
        return p;
    }
    let clamp = |p: Vec2| Vec2::new(p.x.min(g.depth - g.r), p.y.clamp(g.r, g.width - g.r));
    let q = clamp(p);
    let depth = (q - p).length();
    if depth == 0.0 {
        return q;
    }
    clamp(rub(q, (q - p) / depth, depth, q - start, g.friction))
}

impl super::Simulator for QuasiStaticSim {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            kind: crate::sim::BackendKind::QuasiStatic,
            adapter: "the kernel's model in Rust".into(),
            reason: String::new(),
        }
    }

    fn run(&self, jobs: &[Job]) -> Result<Vec<Outcome>> {
        Ok(jobs.par_iter().map(|j| self.rollout(j)).collect())
    }
}
