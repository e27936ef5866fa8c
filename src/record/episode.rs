//! One episode as a Rerun recording.

use std::path::PathBuf;
use std::sync::Mutex;

use glam::DVec2;
use rerun::{
    Boxes3D, Capsules3D, Color, Cylinders3D, LineStrips3D, Quaternion, TextLog, TimeColumn,
    ViewCoordinates,
};

use super::rrd::Rrd;
use super::trial_path;
use crate::execute::{EpisodeObserver, Execution, Recorder};
use crate::planner::Action;
use crate::region::path_region;
use crate::render::{PALETTE, REGION_RGB, TARGET_RGB};
use crate::scene::{Config, Scene};
use crate::sim::{Frame3, Outcome};
use crate::topology::Components;
use crate::walls::arm_length;

/// Simulated time left between one action's end and the next one's start
/// in a recording (s), so the actions stand apart on the timeline.
const GAP: f64 = 0.5;
/// The timeline the episodes are logged on.
const TIMELINE: &str = "sim_time";
/// Grey of the cylinders outside any cluster.
const GREY: (u8, u8, u8) = (160, 160, 160);

/// The recorder of one scene × planner's 3D episodes.
pub struct RerunRecorder<'a> {
    scene: &'a Scene,
    /// The nominal episode's file.
    path: PathBuf,
    /// What the recordings are called in the viewer.
    title: String,
    /// The first error writing a recording, kept for the caller.
    error: Mutex<Option<String>>,
}

impl<'a> RerunRecorder<'a> {
    /// Records the episodes of `planner` on `scene` at `path` (trials beside it).
    pub fn new(scene: &'a Scene, planner: &str, path: PathBuf) -> Self {
        RerunRecorder {
            scene,
            path,
            title: format!("{} by {planner}", scene.name),
            error: Mutex::new(None),
        }
    }

    /// The nominal episode's file.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// The first recording that could not be written, and why.
    pub fn error(&self) -> Option<String> {
        self.error.lock().ok().and_then(|e| e.clone())
    }

    fn fail(&self, e: String) {
        if let Ok(mut slot) = self.error.lock() {
            slot.get_or_insert(e);
        }
    }
}

impl Recorder for RerunRecorder<'_> {
    fn episode(&self, trial: Option<u64>) -> Box<dyn EpisodeObserver + '_> {
        let (path, name) = match trial {
            None => (self.path.clone(), format!("{} (nominal)", self.title)),
            Some(k) => (
                trial_path(&self.path, k),
                format!("{} (trial {})", self.title, k + 1),
            ),
        };
        let mut ep = Episode {
            rrd: Some(Rrd::new("phpush", name, TIMELINE)),
            path,
            owner: self,
            scene: self.scene,
            t0: 0.0,
            last: 0.0,
            colours: Vec::new(),
            frames: Frames::default(),
        };
        ep.shelf();
        Box::new(ep)
    }
}

/// One episode's recording and where it is on the timeline.
struct Episode<'a> {
    /// The recording until it is written to `path`.
    rrd: Option<Rrd>,
    path: PathBuf,
    owner: &'a RerunRecorder<'a>,
    scene: &'a Scene,
    /// The current action's start on the timeline (s).
    t0: f64,
    /// The latest frame's time within the action (s).
    last: f64,
    /// Per obstacle, its colour in the current action (its cluster's).
    colours: Vec<Color>,
    /// The current action's frames, sent as columns when it ends: one
    /// call per entity and action, not per frame, keeps a recorded run's
    /// cost small.
    frames: Frames,
}

/// Frames of one action, column by column.
#[derive(Default)]
struct Frames {
    times: Vec<f64>,
    /// Cylinders per frame.
    counts: Vec<usize>,
    centres: Vec<[f32; 3]>,
    rotations: Vec<Quaternion>,
    colours: Vec<Color>,
    arm_at: Vec<[f32; 3]>,
    arm_turn: Vec<Quaternion>,
}

fn colour(c: (u8, u8, u8)) -> Color {
    Color::from_rgb(c.0, c.1, c.2)
}

fn at(p: DVec2, z: f64) -> [f32; 3] {
    [p.x as f32, p.y as f32, z as f32]
}

impl Episode<'_> {
    /// Logs `what` at `entity`.
    fn log(&mut self, entity: &str, what: &dyn rerun::AsComponents, fixed: bool) {
        if let Some(rrd) = self.rrd.as_mut() {
            rrd.log(entity, what, fixed);
        }
    }

    /// Sends the current action's frames, if any.
    fn send_frames(&mut self) {
        let f = std::mem::take(&mut self.frames);
        let Some(rrd) = self.rrd.as_mut() else { return };
        if f.times.is_empty() {
            return;
        }
        let s = self.scene;
        let n = f.centres.len();
        let time = TimeColumn::new_duration_secs(TIMELINE, f.times.iter().copied());
        let cylinders = Cylinders3D::update_fields()
            .with_lengths(vec![s.object_height as f32; n])
            .with_radii(vec![s.object_radius as f32; n])
            .with_centers(f.centres)
            .with_quaternions(f.rotations)
            .with_colors(f.colours)
            .columns(f.counts.iter().copied());
        let k = f.times.len();
        let arm = Capsules3D::update_fields()
            .with_lengths(vec![arm_length(s) as f32; k])
            .with_radii(vec![s.arm.radius as f32; k])
            .with_translations(f.arm_at)
            .with_quaternions(f.arm_turn)
            .with_colors(vec![Color::from_unmultiplied_rgba(60, 60, 60, 160); k])
            .columns(vec![1; k]);
        match cylinders {
            Ok(c) => rrd.columns("world/cylinders", time.clone(), c),
            Err(e) => rrd.fail(e),
        }
        match arm {
            Ok(a) => rrd.columns("world/arm", time, a),
            Err(e) => rrd.fail(e),
        }
    }

    fn time(&mut self, t: f64) {
        if let Some(rrd) = self.rrd.as_mut() {
            rrd.set_time(t);
        }
    }

    /// The floor, the walls and the frame, once.
    fn shelf(&mut self) {
        let s = self.scene;
        let (d, w) = (s.shelf.depth as f32, s.shelf.width as f32);
        let h = (3.0 * s.object_height as f32).max(0.3);
        let t = 0.02;
        self.log("world", &ViewCoordinates::RIGHT_HAND_Z_UP(), true);
        let boxes = Boxes3D::from_centers_and_half_sizes(
            [
                (d / 2.0, w / 2.0, -t),
                (d / 2.0, -t, h / 2.0),
                (d / 2.0, w + t, h / 2.0),
                (d + t, w / 2.0, h / 2.0),
            ],
            [
                (d / 2.0, w / 2.0, t),
                (d / 2.0, t, h / 2.0),
                (d / 2.0, t, h / 2.0),
                (t, w / 2.0 + 2.0 * t, h / 2.0),
            ],
        )
        .with_colors([Color::from_unmultiplied_rgba(200, 180, 140, 90)]);
        self.log("world/shelf", &boxes, true);
    }
}

impl EpisodeObserver for Episode<'_> {
    fn action(&mut self, k: usize, a: &Action, before: &Config) {
        self.t0 += if k == 0 { 0.0 } else { self.last + GAP };
        self.last = 0.0;
        self.time(self.t0);
        let s = self.scene;
        let radius = a
            .radius
            .map_or("the whole region".into(), |r| format!("r = {r:.3} m"));
        let what = match a.grasp {
            Some(g) => format!("action {}: pick of obstacle {}", k + 1, g.object),
            None => format!(
                "action {}: {} of obstacles {:?} at {radius}",
                k + 1,
                crate::report::variant_name(&a.primitive),
                a.objects
            ),
        };
        self.log("world/log", &TextLog::new(what), false);
        let region = path_region(s, before);
        let mut ring: Vec<[f32; 3]> = region.polygon().iter().map(|p| at(*p, 0.001)).collect();
        ring.push(ring[0]);
        let strip = LineStrips3D::new([ring]).with_colors([colour(REGION_RGB)]);
        self.log("world/path_region", &strip, false);
        let z = s.arm.push_height_for(s.object_height);
        let path: Vec<[f32; 3]> = a.waypoints.iter().map(|p| at(*p, z)).collect();
        let c = colour(PALETTE[k % PALETTE.len()]);
        self.log(
            "world/plan",
            &LineStrips3D::new([path]).with_colors([c]),
            false,
        );
        // The clusters of Π(X)'s obstacles at the action's radius.
        let members: Vec<usize> = region.obstacles.clone();
        let points: Vec<DVec2> = members.iter().map(|&i| before.obstacles[i]).collect();
        let groups = Components::at_radius(&points, a.radius.unwrap_or(f64::INFINITY));
        self.colours = vec![colour(GREY); before.obstacles.len()];
        for (g, group) in groups.groups.iter().enumerate() {
            for &m in group {
                self.colours[members[m]] = colour(PALETTE[g % PALETTE.len()]);
            }
        }
    }

    fn frame(&mut self, f: &Frame3) {
        self.last = f.t;
        let fr = &mut self.frames;
        fr.times.push(self.t0 + f.t);
        fr.counts.push(f.cylinders.len());
        for c in &f.cylinders {
            fr.centres.push(c.centre);
            fr.rotations.push(Quaternion::from_xyzw(c.rotation));
            fr.colours.push(match c.obstacle {
                None => colour(TARGET_RGB),
                Some(i) => self.colours.get(i).copied().unwrap_or(colour(GREY)),
            });
        }
        // The capsule runs along its +Z from its translation, the link's
        // far end: a quarter turn about Z × heading lays +Z on the heading.
        let tail = f.tip - f.heading * arm_length(self.scene);
        let h = f.heading.normalize_or(DVec2::X);
        let q = std::f32::consts::FRAC_1_SQRT_2;
        fr.arm_at.push(at(tail, f.tip_z));
        fr.arm_turn.push(Quaternion::from_xyzw([
            -(h.y as f32) * q,
            h.x as f32 * q,
            0.0,
            q,
        ]));
    }

    fn outcome(&mut self, out: &Outcome) {
        self.send_frames();
        self.time(self.t0 + self.last);
        let mark = [
            (
                out.stalled,
                "the arm stalled at its force limit and retracted",
            ),
            (out.jammed, "a cylinder jammed"),
            (out.missed_grasp, "the tool closed on nothing"),
        ];
        for (_, m) in mark.iter().filter(|(on, _)| *on) {
            self.log("world/log", &TextLog::new(*m).with_level("WARN"), false);
        }
        if let Some(f) = out.failure() {
            let t = TextLog::new(format!("broke a rule: {f}")).with_level("ERROR");
            self.log("world/log", &t, false);
        }
    }

    fn finished(&mut self, e: &Execution) {
        self.time(self.t0 + self.last + GAP);
        let t = match e.failure {
            None => TextLog::new("success: the reach is clear").with_level("INFO"),
            Some(f) => TextLog::new(format!("failure: {f}")).with_level("ERROR"),
        };
        self.log("world/log", &t, false);
        self.close();
    }
}

impl Episode<'_> {
    /// Writes the recording, once; a failure is kept for the caller.
    fn close(&mut self) {
        if let Some(rrd) = self.rrd.take()
            && let Err(e) = rrd.write(&self.path)
        {
            self.owner.fail(format!("{}: {e}", self.path.display()));
        }
    }
}

/// An episode cut short (an error) still leaves what it logged.
impl Drop for Episode<'_> {
    fn drop(&mut self) {
        self.close();
    }
}
