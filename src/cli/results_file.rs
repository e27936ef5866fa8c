//! The results file of a bench run: one writer at a time, replaced only
//! through an atomic rename, and only ever a regular file.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use serde_json::Value;

use phpush::error::Error;

/// Exclusive use of a results file for as long as this lives: an advisory
/// lock on `<file>.lock` beside it (a lock on the file itself would not
/// survive the atomic rename that rewrites it).
pub struct ResultsLock {
    _file: File,
}

impl ResultsLock {
    /// Takes the lock, or refuses at once, naming the process that holds it.
    pub fn take(path: &Path) -> phpush::Result<Self> {
        regular_or_absent(path)?;
        let lock_path = lock_path(path);
        regular_or_absent(&lock_path)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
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

/// `path` is a regular file or nothing: a directory, a device, a FIFO or a
/// symbolic link is refused before any work, and never replaced.
pub fn regular_or_absent(path: &Path) -> phpush::Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(path, e)),
        Ok(m) if m.file_type().is_symlink() => Err(Error::invalid(
            path,
            "is a symbolic link; give the results file itself (phpush does not replace links)",
        )),
        Ok(m) if m.is_dir() => Err(Error::invalid(
            path,
            "is a directory; give a file name for the results, e.g. DIR/results.jsonl",
        )),
        Ok(m) if !m.is_file() => Err(Error::invalid(
            path,
            "is not a regular file (a device or a pipe); results go to regular files only",
        )),
        Ok(_) => Ok(()),
    }
}

/// Writes `lines` to `path` through a fresh temporary file in the same
/// directory and an atomic rename, so a kill never leaves it half-written.
pub fn rewrite(path: &Path, lines: &[Value]) -> phpush::Result<()> {
    let dir = match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d,
        None => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(|e| Error::io(dir, e))?;
    for l in lines {
        let text = serde_json::to_string(l).map_err(|e| Error::Input(e.to_string()))?;
        writeln!(tmp, "{text}").map_err(|e| Error::io(tmp.path(), e))?;
    }
    tmp.flush().map_err(|e| Error::io(tmp.path(), e))?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}
