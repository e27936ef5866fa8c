//! phpush's own lines on stderr. Each names the part that spoke
//! (`phpush bench: ...`, `phpush gpu: ...`), so they are told apart from
//! what drivers and loaders print into the same stream.

/// Prints `msg` on stderr as `phpush PART: msg`.
pub fn note(part: &str, msg: impl std::fmt::Display) {
    eprintln!("phpush {part}: {msg}");
}
