//! Recordings of the 3D episodes that judge a plan, for the Rerun viewer
//! (`solve --record FILE.rrd`, `bench --record DIR`; the `rerun` feature).
//!
//! A `RerunRecorder` (with the feature) is the [`Recorder`](crate::execute::Recorder) of one
//! scene × planner: the nominal 3D episode goes to its file and, with
//! trials, trial k to its own file beside it ([`trial_path`]). Each file
//! holds the shelf, the cylinders as 3D cylinders over simulated time
//! (`sim_time`), the arm capsule, Π(X) and the clusters at each action's
//! radius as it begins, each action's name and path, and the stalls, jams
//! and the verdict as text. `rerun FILE.rrd` plays it.

#[cfg(feature = "rerun")]
mod episode;
#[cfg(feature = "rerun")]
mod rrd;

use std::path::{Path, PathBuf};

#[cfg(feature = "rerun")]
pub use episode::RerunRecorder;

use crate::error::{Error, Result};

/// Whether this build can record (the `rerun` feature).
pub const AVAILABLE: bool = cfg!(feature = "rerun");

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
