//! Scene discovery: the files of a run and the table folder of each.

use std::path::{Component, PathBuf};

use crate::error::{Error, Result};
use crate::scene::{Scene, load_scene, scene_files};

/// A scene of a run, with the folder that keys its table row.
#[derive(Clone, Debug)]
pub struct SceneEntry {
    /// The file, as found.
    pub path: PathBuf,
    /// The table's folder ([`folders`]).
    pub folder: String,
    /// The scene.
    pub scene: Scene,
}

/// The scene files under `paths` (directories searched recursively),
/// loaded; none at all is an error.
pub fn discover(paths: &[PathBuf]) -> Result<Vec<SceneEntry>> {
    let files = scene_files(paths)?;
    if files.is_empty() {
        let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        return Err(Error::Input(format!(
            "no scene files (*.json) in {}",
            names.join(", ")
        )));
    }
    let folders = folders(&files);
    files
        .into_iter()
        .zip(folders)
        .map(|(path, folder)| {
            let scene = load_scene(&path)?;
            Ok(SceneEntry {
                path,
                folder,
                scene,
            })
        })
        .collect()
}

/// The table's folder of each scene file: its directory with the part every
/// file's directory shares taken off (`scenes/random` is `random` when
/// `scenes` is what was given, and `easy/random` stays apart from
/// `hard/random`); where that leaves nothing, the directory's own name.
pub fn folders(files: &[PathBuf]) -> Vec<String> {
    let dirs: Vec<Vec<String>> = files
        .iter()
        .map(|f| {
            f.parent()
                .map(|d| {
                    d.components()
                        .filter(|c| !matches!(c, Component::CurDir))
                        // The root joins as the leading `/` of an absolute path.
                        .map(|c| match c {
                            Component::RootDir => String::new(),
                            c => c.as_os_str().to_string_lossy().into_owned(),
                        })
                        .collect()
                })
                .unwrap_or_default()
        })
        .collect();
    let shared = dirs.first().map_or(0, |first| {
        (0..first.len())
            .take_while(|&k| dirs.iter().all(|d| d.get(k) == first.get(k)))
            .count()
    });
    dirs.iter()
        .map(|d| {
            if d.len() > shared {
                d[shared..].join("/")
            } else {
                d.last().cloned().unwrap_or_else(|| ".".into())
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(paths: &[&str]) -> Vec<String> {
        folders(&paths.iter().map(PathBuf::from).collect::<Vec<_>>())
    }

    #[test]
    fn folders_drop_the_shared_part_and_keep_absolute_paths_readable() {
        assert_eq!(
            of(&["scenes/random/a.json", "scenes/dense/b.json"]),
            ["random", "dense"]
        );
        assert_eq!(
            of(&["scenes/papallas/s1.json", "/tmp/held/x.json"]),
            ["scenes/papallas", "/tmp/held"]
        );
        assert_eq!(
            of(&["/tmp/held/x.json", "/tmp/held/y.json"]),
            ["held", "held"]
        );
        assert_eq!(of(&["./a.json"]), ["."]);
    }
}
