//! Files phpush writes: only regular files, never through a symbolic link,
//! never into a folder that does not exist, and always whole. The bytes go
//! to a fresh sibling that is renamed over the target, so a failed write (a
//! full disk, a kill) leaves the old file or none, never a truncated one. A
//! new file takes the process's umask; a replaced one keeps its mode.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// `path` is a regular file or nothing: a directory, a device, a FIFO or a
/// symbolic link is refused before any work, and never replaced.
pub fn regular_or_absent(path: &Path) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(path, e)),
        Ok(m) if m.file_type().is_symlink() => Err(Error::invalid(
            path,
            "is a symbolic link; give the file itself (phpush does not write through links)",
        )),
        Ok(m) if m.is_dir() => Err(Error::invalid(
            path,
            "is a directory; give a file name, e.g. DIR/results.jsonl",
        )),
        Ok(m) if !m.is_file() => Err(Error::invalid(
            path,
            "is not a regular file (a device or a pipe); phpush writes regular files only",
        )),
        Ok(_) => Ok(()),
    }
}

/// The folder `path` goes in, which must exist: phpush does not make
/// folders for the files it is asked to write.
pub fn existing_parent(path: &Path) -> Result<&Path> {
    let dir = parent(path);
    if dir.is_dir() {
        Ok(dir)
    } else {
        Err(Error::invalid(
            path,
            format!(
                "its folder {} does not exist; make it first (phpush does not create folders for the files it writes)",
                dir.display()
            ),
        ))
    }
}

/// Writes `bytes` to `path` whole, or leaves it as it was.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    write_with(path, |w| w.write_all(bytes))
}

/// Writes what `fill` writes to `path` whole, or leaves it as it was: as
/// [`write_file`], for output made as it is written.
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    regular_or_absent(path)?;
    let dir = existing_parent(path)?;
    let old = std::fs::metadata(path).ok();
    let mode = old.as_ref().map(|m| m.permissions());
    if mode.is_some() {
        // A file the user may not write is not replaced behind its back.
        std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
    }
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy());
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // As a plain create would: 0666 less the umask (tempfile's own is 0600).
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = builder.tempfile_in(dir).map_err(|e| Error::io(path, e))?;
    let mut buffered = std::io::BufWriter::new(tmp.as_file_mut());
    fill(&mut buffered)
        .and_then(|()| buffered.flush())
        .map_err(|e| Error::io(path, e))?;
    drop(buffered);
    tmp.as_file()
        .sync_all()
        .and_then(|()| match mode {
            Some(m) => tmp.as_file().set_permissions(m),
            None => Ok(()),
        })
        .and_then(|()| keep_owner(tmp.as_file(), old.as_ref()))
        .map_err(|e| Error::io(path, e))?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// `out` is none of `inputs`, and, with `folders`, not inside a folder one
/// of them was read from: a results file there would be read as a scene by
/// the next run over that folder.
pub fn apart_from_inputs(out: &Path, inputs: &[&Path], folders: bool) -> Result<()> {
    let Some(target) = resolved(out) else {
        return Ok(());
    };
    for input in inputs {
        let Ok(input) = input.canonicalize() else {
            continue;
        };
        if input == target {
            return Err(Error::invalid(
                out,
                "is one of this command's inputs; give another file to write",
            ));
        }
        let dir = input.parent().filter(|_| folders);
        if let Some(dir) = dir.filter(|d| target.starts_with(d)) {
            return Err(Error::invalid(
                out,
                format!(
                    "is inside {}, a folder this run reads scenes from; write results elsewhere",
                    dir.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Where `path` is or would be: its folder resolved, then its name.
fn resolved(path: &Path) -> Option<std::path::PathBuf> {
    Some(parent(path).canonicalize().ok()?.join(path.file_name()?))
}

/// The folder `path` names its file in: "." for a bare file name.
fn parent(path: &Path) -> &Path {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d,
        None => Path::new("."),
    }
}

/// Makes the folder `dir` for a command's output files unless it is there;
/// its own parent must exist (a mistyped path is not made whole).
pub fn make_folder(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        return Ok(());
    }
    existing_parent(dir)?;
    std::fs::create_dir(dir).map_err(|e| Error::io(dir, e))
}

/// Gives the replacement the replaced file's owner and group where the
/// system lets us (root rewriting another user's file does not take it
/// over); where it does not, the replacement stays ours, as any rewrite's.
#[cfg(unix)]
fn keep_owner(file: &std::fs::File, old: Option<&std::fs::Metadata>) -> std::io::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let Some(m) = old else { return Ok(()) };
    let mine = file.metadata()?;
    if (mine.uid(), mine.gid()) == (m.uid(), m.gid()) {
        return Ok(());
    }
    let _ = std::os::unix::fs::fchown(file, Some(m.uid()), Some(m.gid()));
    Ok(())
}

#[cfg(not(unix))]
fn keep_owner(_: &std::fs::File, _: Option<&std::fs::Metadata>) -> std::io::Result<()> {
    Ok(())
}
