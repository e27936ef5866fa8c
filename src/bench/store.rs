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

/// What a results file holds: the lines that read as reports, once per key
/// (the first), and the lines that do not fit.
#[derive(Debug, Default)]
pub struct ValidLines {
    /// The reports.
    pub lines: Vec<SolveReport>,
    /// Numbers (from 1) of the non-empty lines that are not reports: a
    /// line cut short by a kill, or one from an older or foreign format.
    pub unreadable: Vec<usize>,
    /// The last of `unreadable` is the file's last line, the one a kill
    /// cuts short.
    pub cut_last: bool,
    /// Numbers of lines of a pair already read whose result differs from
    /// the first line's (planning time and shard aside).
    pub conflicting: Vec<usize>,
    /// Lines of a pair already read with the same result.
    pub duplicates: usize,
}

impl ValidLines {
    /// The lines that are not reports, less a cut-short last line unless
    /// `cut_last_too` (a kill leaves one, and a resume runs its pair again).
    pub fn garbage(&self, cut_last_too: bool) -> &[usize] {
        let cut = usize::from(self.cut_last && !cut_last_too);
        &self.unreadable[..self.unreadable.len() - cut]
    }

    /// The numbers of the lines that are neither reports nor repeats of
    /// one with the same result, in file order ([`ValidLines::garbage`]).
    pub fn bad_lines(&self, cut_last_too: bool) -> Vec<usize> {
        let mut bad: Vec<usize> = self
            .garbage(cut_last_too)
            .iter()
            .chain(&self.conflicting)
            .copied()
            .collect();
        bad.sort_unstable();
        bad
    }
}

/// Whether two lines of one pair give the same result: everything but the
/// planning time and the shard that ran it.
pub(super) fn same_result(a: &SolveReport, b: &SolveReport) -> bool {
    let mut a = a.clone();
    a.planning_time_s = b.planning_time_s;
    a.shard.clone_from(&b.shard);
    a == *b
}

/// The reports in `path` (none when it does not exist).
pub fn read_valid(path: &Path) -> Result<ValidLines> {
    if !path.exists() {
        return Ok(ValidLines::default());
    }
    let text =
        crate::input::read_text_limited(path, crate::input::MAX_RESULTS_BYTES, "results file")?;
    let all: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| (i + 1, l))
        .collect();
    let mut first: HashMap<PairKey, usize> = HashMap::new();
    let mut v = ValidLines::default();
    for (k, &(n, l)) in all.iter().enumerate() {
        match serde_json::from_str::<SolveReport>(l) {
            Ok(r) => match first.get(&key(&r)) {
                None => {
                    first.insert(key(&r), v.lines.len());
                    v.lines.push(r);
                }
                Some(&i) if same_result(&v.lines[i], &r) => v.duplicates += 1,
                Some(_) => v.conflicting.push(n),
            },
            Err(_) => {
                v.unreadable.push(n);
                v.cut_last = k + 1 == all.len();
            }
        }
    }
    Ok(v)
}

/// The lines of `path` a resume keeps: made with this run's settings
/// (`fingerprint`), on one of its scenes as it is now. If any other line is
/// there, the file is first copied aside whole, so nothing is lost.
pub fn resumable(
    path: &Path,
    scenes: &[SceneEntry],
    fingerprint: &str,
    skip_bad_lines: bool,
) -> Result<Vec<SolveReport>> {
    let mut valid = read_valid(path)?;
    let bad = valid.bad_lines(false);
    if !bad.is_empty() && !skip_bad_lines {
        return Err(Error::invalid(
            path,
            format!(
                "{}: {} lines are not result lines or repeat a pair with another result; \
                 give --skip-bad-lines to set them aside (the file is copied first) and resume",
                valid_lines_phrase(&bad),
                bad.len()
            ),
        ));
    }
    let hashes: HashMap<String, String> = scenes
        .iter()
        .map(|e| (e.path.display().to_string(), e.scene.content_hash()))
        .collect();
    let matches = |l: &SolveReport| {
        l.run.fingerprint == fingerprint && hashes.get(&l.scene) == Some(&l.scene_hash)
    };
    let (keep, other): (Vec<_>, Vec<_>) = std::mem::take(&mut valid.lines)
        .into_iter()
        .partition(matches);
    let mut why = Vec::new();
    if !other.is_empty() {
        why.push(format!(
            "{} came from other settings, another version or other (or changed) scenes",
            other.len()
        ));
    }
    let garbage = valid.garbage(false);
    if !garbage.is_empty() {
        why.push(format!(
            "{} are not result lines ({})",
            garbage.len(),
            valid_lines_phrase(garbage)
        ));
    }
    if !valid.conflicting.is_empty() {
        why.push(format!(
            "{} repeat a pair with another result ({}; the first is kept)",
            valid.conflicting.len(),
            valid_lines_phrase(&valid.conflicting)
        ));
    }
    if !why.is_empty() {
        let backup = backup_name(path);
        std::fs::copy(path, &backup).map_err(|e| Error::io(&backup, e))?;
        crate::log::note(
            "bench",
            format!(
                "{}: lines not resumed: {} (the whole file was copied to {} first)",
                path.display(),
                why.join("; "),
                backup.display()
            ),
        );
    }
    Ok(keep)
}

/// "line 3, 7" for a message (the first few).
pub(super) fn valid_lines_phrase(lines: &[usize]) -> String {
    let shown: Vec<String> = lines.iter().take(5).map(|n| n.to_string()).collect();
    let more = lines.len().saturating_sub(5);
    let tail = if more > 0 {
        format!(" and {more} more")
    } else {
        String::new()
    };
    format!("line {}{tail}", shown.join(", "))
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
