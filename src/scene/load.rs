use std::path::{Path, PathBuf};

use serde_json::Value;

use super::Scene;
use super::validate::validate;
use crate::error::{Error, Result};

const TOP_KEYS: &[&str] = &[
    "name",
    "source",
    "units",
    "shelf",
    "object_radius",
    "object_height",
    "target",
    "obstacles",
    "arm",
    "seed",
    "generator",
];
const SHELF_KEYS: &[&str] = &["depth", "width"];
const ARM_KEYS: &[&str] = &[
    "radius",
    "gripper_width",
    "speed",
    "push_height",
    "max_force",
    "tool",
    "gripper_aperture",
    "grasp_time",
    "place",
];

/// Reads, parses and validates the scene file at `path`.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let bytes = crate::input::read_limited(path, crate::input::MAX_SCENE_BYTES, "scene file")?;
    parse_scene(&bytes, path)
}

/// Parses and validates scene JSON; `path` only names the source in errors.
pub fn parse_scene(bytes: &[u8], path: &Path) -> Result<Scene> {
    let bad = |m: String| Error::invalid(path, m);
    let text = std::str::from_utf8(bytes)
        .map_err(|e| bad(format!("not a UTF-8 text file ({e}); expected scene JSON")))?;
    // A byte-order mark is not JSON, but editors write one.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(bad("empty file; expected scene JSON".into()));
    }
    // serde_json keeps the last of a repeated key; a scene must say it once.
    serde_json::from_str::<NoDuplicateKeys>(text).map_err(|e| bad(format!("invalid JSON: {e}")))?;
    let value: Value = serde_json::from_str(text).map_err(|e| bad(format!("invalid JSON: {e}")))?;
    check_keys(&value).map_err(bad)?;
    let mut scene: Scene = serde_path_to_error::deserialize(value).map_err(|e| {
        let at = e.path().to_string();
        bad(format!("{}: {}", at, e.into_inner()))
    })?;
    if scene.name.is_empty() {
        scene.name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
    }
    validate(&scene).map_err(bad)?;
    Ok(scene)
}

/// Names the first unknown key, so a typo is not silently ignored.
fn check_keys(value: &Value) -> std::result::Result<(), String> {
    let Value::Object(top) = value else {
        return Err("expected a JSON object at the top level".into());
    };
    unknown(top, TOP_KEYS, "")?;
    if let Some(Value::Object(shelf)) = top.get("shelf") {
        unknown(shelf, SHELF_KEYS, "shelf.")?;
    }
    if let Some(Value::Object(arm)) = top.get("arm") {
        unknown(arm, ARM_KEYS, "arm.")?;
    }
    Ok(())
}

/// A JSON document walked only to refuse an object that names a key twice.
struct NoDuplicateKeys;

impl<'de> serde::Deserialize<'de> for NoDuplicateKeys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(NoDuplicateKeys)
    }
}

impl<'de> serde::de::Visitor<'de> for NoDuplicateKeys {
    type Value = NoDuplicateKeys;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(
        self,
        mut map: A,
    ) -> std::result::Result<Self::Value, A::Error> {
        let mut seen = std::collections::HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                return Err(serde::de::Error::custom(format!(
                    "the key \"{key}\" appears twice in one object"
                )));
            }
            map.next_value::<NoDuplicateKeys>()?;
        }
        Ok(NoDuplicateKeys)
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(
        self,
        mut seq: A,
    ) -> std::result::Result<Self::Value, A::Error> {
        while seq.next_element::<NoDuplicateKeys>()?.is_some() {}
        Ok(NoDuplicateKeys)
    }

    fn visit_bool<E>(self, _: bool) -> std::result::Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_i64<E>(self, _: i64) -> std::result::Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_u64<E>(self, _: u64) -> std::result::Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_f64<E>(self, _: f64) -> std::result::Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_str<E>(self, _: &str) -> std::result::Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_unit<E>(self) -> std::result::Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
}

fn unknown(
    map: &serde_json::Map<String, Value>,
    known: &[&str],
    prefix: &str,
) -> std::result::Result<(), String> {
    match map.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(format!(
            "unknown key '{prefix}{k}' (known keys: {})",
            known.join(", ")
        )),
        None => Ok(()),
    }
}

/// Expands files and directories into the sorted list of `*.json` scene files.
///
/// Directories are walked recursively, each real directory once (so a
/// symbolic-link loop ends), taking regular files whose name ends in `.json`
/// in any case; anything else with such a name (a FIFO, a device) is skipped
/// with a note on stderr. A file given by name is taken whatever its
/// extension, so a mistyped path still gets a clear error from the loader.
/// Paths are tidied (`./a/../b` is `b`), and a file reached twice (through
/// a link, or given twice) is listed once.
pub fn scene_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut dirs = std::collections::HashSet::new();
    for p in paths {
        let p = tidy(p);
        if p.is_dir() {
            walk(&p, &mut out, &mut dirs)?;
        } else if p.exists() {
            out.push(p);
        } else {
            return Err(Error::invalid(&p, "No such file or directory"));
        }
    }
    let mut seen = std::collections::HashSet::new();
    out.retain(|f| seen.insert(std::fs::canonicalize(f).unwrap_or_else(|_| f.clone())));
    Ok(out)
}

/// `p` without `.` components and with `dir/..` pairs removed.
fn tidy(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}

fn walk(
    dir: &Path,
    out: &mut Vec<PathBuf>,
    seen: &mut std::collections::HashSet<PathBuf>,
) -> Result<()> {
    let real = std::fs::canonicalize(dir).map_err(|e| Error::io(dir, e))?;
    if !seen.insert(real) {
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        let is_json = p
            .extension()
            .is_some_and(|x| x.eq_ignore_ascii_case("json"));
        if p.is_dir() {
            walk(&p, out, seen)?;
        } else if is_json && p.is_file() {
            out.push(p);
        } else if is_json {
            crate::log::note(
                "scenes",
                format!("skipping {}: not a regular file", p.display()),
            );
        }
    }
    Ok(())
}
