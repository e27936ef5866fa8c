//! The results file of a bench run: one writer at a time, replaced only
//! through an atomic rename, only ever a regular file, and never
//! overwritten without a copy of what it held.

use std::collections::{HashMap, HashSet};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use super::discover::SceneEntry;
use super::keys::{PairKey, key};
use crate::error::{Error, Result};
pub use crate::output::regular_or_absent;
use crate::output::{existing_parent, write_file};
use crate::report::SolveReport;

/// Exclusive use of a results file for as long as this lives: an advisory
/// lock on `<file>.lock` beside it (a lock on the file itself would not
/// survive the atomic rename that rewrites it).
pub struct ResultsLock {
    _file: File,
}

impl ResultsLock {
    /// Takes the lock, or refuses at once, naming the process that holds it.
    pub fn take(path: &Path) -> Result<Self> {
        regular_or_absent(path)?;
        existing_parent(path)?;
        let lock_path = lock_path(path);
        regular_or_absent(&lock_path)?;
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock_path)
            .map_err(|e| Error::io(&lock_path, e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                let who = if holder.is_empty() {
                    "another phpush bench".to_string()
                } else {
                    format!("another phpush bench (pid {holder})")
                };
                return Err(Error::invalid(
                    path,
                    format!(
                        "{who} is writing this results file; wait for it to finish, or give another --out"
                    ),
                ));
            }
            Err(TryLockError::Error(e)) => return Err(Error::io(&lock_path, e)),
        }
        let pid = std::process::id().to_string();
        file.set_len(0)
            .and_then(|_| file.rewind())
            .and_then(|_| file.write_all(pid.as_bytes()))
            .map_err(|e| Error::io(&lock_path, e))?;
        Ok(ResultsLock { _file: file })
    }
}

fn lock_path(path: &Path) -> PathBuf {
    let mut p = path.as_os_str().to_owned();
    p.push(".lock");
    PathBuf::from(p)
}

/// Writes `lines` to `path` whole ([`write_file`]), so a kill never leaves
/// it half-written.
pub fn rewrite(path: &Path, lines: &[SolveReport]) -> Result<()> {
    let text: String = lines.iter().map(|l| l.to_json() + "\n").collect();
    write_file(path, text.as_bytes())
}

/// The lines of a results file that read as reports, once per key (the
/// first), and how many non-empty lines did not (a line cut short by a
/// kill, or one from an older or foreign format).
pub struct ValidLines {
    /// The reports.
    pub lines: Vec<SolveReport>,
    /// Lines that are not reports; the last line of the file not counted.
    pub unreadable: usize,
}

/// The reports in `path` (none when it does not exist).
pub fn read_valid(path: &Path) -> Result<ValidLines> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(ValidLines {
                lines: Vec::new(),
                unreadable: 0,
            });
        }
        Err(e) => return Err(Error::io(path, e)),
    };
    let all: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let mut seen = HashSet::new();
    let mut lines = Vec::new();
    let mut unreadable = 0;
    for (i, l) in all.iter().enumerate() {
        match serde_json::from_str::<SolveReport>(l) {
            Ok(r) => {
                if seen.insert(key(&r)) {
                    lines.push(r);
                }
            }
            // A kill leaves at most the last line half-written: that one is
            // simply run again.
            Err(_) if i + 1 == all.len() => {}
            Err(_) => unreadable += 1,
        }
    }
    Ok(ValidLines { lines, unreadable })
}

/// The lines of `path` a resume keeps: made with this run's settings
/// (`fingerprint`), on one of its scenes as it is now. If any other line is
/// there, the file is first copied aside whole, so nothing is lost.
pub fn resumable(
    path: &Path,
    scenes: &[SceneEntry],
    fingerprint: &str,
) -> Result<Vec<SolveReport>> {
    let valid = read_valid(path)?;
    let hashes: HashMap<String, String> = scenes
        .iter()
        .map(|e| (e.path.display().to_string(), e.scene.content_hash()))
        .collect();
    let matches = |l: &SolveReport| {
        l.run.fingerprint == fingerprint && hashes.get(&l.scene) == Some(&l.scene_hash)
    };
    let (keep, other): (Vec<_>, Vec<_>) = valid.lines.into_iter().partition(matches);
    let dropped = other.len() + valid.unreadable;
    if dropped > 0 {
        let backup = backup_name(path);
        std::fs::copy(path, &backup).map_err(|e| Error::io(&backup, e))?;
        crate::log::note(
            "bench",
            format!(
                "{}: {dropped} lines came from other settings, another version or other (or changed) scenes; \
                 they are not resumed (the whole file was copied to {} first)",
                path.display(),
                backup.display()
            ),
        );
    }
    Ok(keep)
}

fn backup_name(path: &Path) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut backup = path.as_os_str().to_owned();
    backup.push(format!(".{secs}.bak"));
    PathBuf::from(backup)
}

/// A fresh run never overwrites earlier results: a non-empty `path` is moved
/// aside to `path.<unix seconds>.bak` first.
pub fn keep_old_results(path: &Path) -> Result<()> {
    let has_results = std::fs::metadata(path).is_ok_and(|m| m.len() > 0);
    if !has_results {
        return Ok(());
    }
    let backup = backup_name(path);
    std::fs::rename(path, &backup).map_err(|e| Error::io(path, e))?;
    crate::log::note(
        "bench",
        format!(
            "{} had results from an earlier run; kept them as {} (use --resume to continue a run)",
            path.display(),
            backup.display()
        ),
    );
    Ok(())
}

/// The keys already in `lines`.
pub fn keys(lines: &[SolveReport]) -> HashSet<PairKey> {
    lines.iter().map(key).collect()
}
