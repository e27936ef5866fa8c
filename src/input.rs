//! Reading input files with a size limit checked before the bytes are
//! kept: a regular file by its length, a stream (a pipe, `/dev/zero`) by
//! the bytes read so far, so no input can make phpush read without end.
//! Each kind of file has its limit here (docs/design.md, "Limits").

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// Largest scene file: far past what the 10,000 obstacles a scene may hold
/// take as JSON.
pub const MAX_SCENE_BYTES: u64 = 8 << 20;
/// Largest plan file (a `solve --json` document).
pub const MAX_PLAN_BYTES: u64 = 64 << 20;
/// Largest points CSV for `h0`.
pub const MAX_POINTS_BYTES: u64 = 64 << 20;
/// Largest results file: a million result lines.
pub const MAX_RESULTS_BYTES: u64 = 4 << 30;

/// The bytes of `path`, refused past `limit` bytes; `what` names the kind
/// of file in the message.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let too_big = || {
        Error::invalid(
            path,
            format!(
                "is larger than {}, the most a {what} may be; is it the right file?",
                size(limit)
            ),
        )
    };
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if meta.is_file() && meta.len() > limit {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(too_big());
    }
    Ok(bytes)
}

/// As [`read_limited`], as text.
pub fn read_text_limited(path: &Path, limit: u64, what: &str) -> Result<String> {
    let bytes = read_limited(path, limit, what)?;
    String::from_utf8(bytes)
        .map_err(|e| Error::invalid(path, format!("is not UTF-8 text ({e}); expected a {what}")))
}

fn size(bytes: u64) -> String {
    if bytes >= 1 << 30 {
        format!("{} GiB", bytes >> 30)
    } else {
        format!("{} MiB", bytes >> 20)
    }
}
