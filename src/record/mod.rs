//! Recordings of the 3D episodes that judge a plan, for the Rerun viewer
//! (`solve --record FILE.rrd`, `bench --record DIR`; the `rerun` feature).
//!
//! A `RerunRecorder` (with the feature) is the [`Recorder`] of one
//! scene × planner: the nominal 3D episode goes to its file and, with
//! trials, trial k to its own file beside it ([`trial_path`]). Each file
//! holds the shelf, the cylinders as 3D cylinders over simulated time
//! (`sim_time`), the arm capsule, Π(X) and the clusters at each action's
//! radius as it begins, each action's name and path, and the stalls, jams
//! and the verdict as text. `rerun FILE.rrd` plays it. Callers hold a
//! [`Recording`], which is the same in every build.

#[cfg(feature = "rerun")]
mod episode;
#[cfg(feature = "rerun")]
mod rrd;

use std::path::{Path, PathBuf};

#[cfg(feature = "rerun")]
pub use episode::RerunRecorder;

use crate::error::{Error, Result};
use crate::execute::Recorder;
use crate::scene::Scene;

/// Whether this build can record (the `rerun` feature).
pub const AVAILABLE: bool = cfg!(feature = "rerun");

/// One scene × planner's recording when a run records, in any build, so
/// its callers need no `cfg`: without the `rerun` feature
/// [`check_target`] refused `--record` before the run, and there is
/// nothing to record.
pub struct Recording<'a> {
    #[cfg(feature = "rerun")]
    inner: Option<RerunRecorder<'a>>,
    _scene: std::marker::PhantomData<&'a Scene>,
}

impl<'a> Recording<'a> {
    /// The episodes of `planner` on `scene`, recorded at `path` if given.
    pub fn new(scene: &'a Scene, planner: &str, path: Option<PathBuf>) -> Self {
        #[cfg(not(feature = "rerun"))]
        let _ = (scene, planner, path);
        Recording {
            #[cfg(feature = "rerun")]
            inner: path.map(|p| RerunRecorder::new(scene, planner, p)),
            _scene: std::marker::PhantomData,
        }
    }

    /// What [`crate::report::Context::record`] takes.
    pub fn recorder(&self) -> Option<&dyn Recorder> {
        #[cfg(feature = "rerun")]
        return self.inner.as_ref().map(|r| r as &dyn Recorder);
        #[cfg(not(feature = "rerun"))]
        return None;
    }

    /// Once the run is over: the nominal episode's file, and the first
    /// recording that could not be written; `None` when nothing recorded.
    pub fn outcome(&self) -> Option<(&Path, Option<String>)> {
        #[cfg(feature = "rerun")]
        return self.inner.as_ref().map(|r| (r.path(), r.error()));
        #[cfg(not(feature = "rerun"))]
        return None;
    }
}

/// Checks, before a run, that a recording can go to `path`: this build
/// records, and the path names a `.rrd` file in a folder that exists (a
/// file already there is replaced), or a folder (`folder`) that is made.
pub fn check_target(path: &Path, folder: bool) -> Result<()> {
    if !AVAILABLE {
        return Err(Error::Input(
            "--record needs phpush built with the rerun feature \
             (cargo build --release --features rerun)"
                .into(),
        ));
    }
    if folder {
        return crate::output::make_folder(path);
    }
    if path.extension().is_none_or(|e| e != "rrd") {
        return Err(Error::invalid(path, "a recording's file name ends in .rrd"));
    }
    crate::output::existing_parent(path)?;
    crate::output::regular_or_absent(path)
}

/// Where a bench run's recording of `planner` on `entry` goes in `dir`:
/// `DIR/FOLDER/SCENE.PLANNER.rrd`, with the noise level before `.rrd` when
/// the run has several (`condition`, spaces as `_`).
pub fn bench_path(
    dir: &Path,
    entry: &crate::bench::SceneEntry,
    planner: &str,
    condition: Option<&str>,
) -> PathBuf {
    let stem = entry
        .path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    let level = condition.map_or(String::new(), |c| format!(".{}", c.replace(' ', "_")));
    dir.join(&entry.folder)
        .join(format!("{stem}.{planner}{level}.rrd"))
}

/// Where trial `k` of the episode recorded at `path` goes: `NAME.rrd` →
/// `NAME.trial-K.rrd`, K from 1.
pub fn trial_path(path: &Path, k: u64) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(Default::default, |s| s.to_os_string());
    let mut name = stem;
    name.push(format!(".trial-{}.rrd", k + 1));
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trials_go_beside_the_nominal_episode() {
        let p = Path::new("out/s1.phis+.rrd");
        assert_eq!(trial_path(p, 0), Path::new("out/s1.phis+.trial-1.rrd"));
    }
}
