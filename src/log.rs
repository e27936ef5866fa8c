//! phpush's own lines on stderr. Each names the part that spoke
//! (`phpush bench: ...`, `phpush gpu: ...`), so they are told apart from
//! what drivers and loaders print into the same stream.

/// Prints `msg` on stderr as `phpush PART: msg`. A failed write (stderr on
/// a full disk) is let pass: these lines report progress, and a run must
/// not die with its results for want of them.
pub fn note(part: &str, msg: impl std::fmt::Display) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "phpush {part}: {msg}");
}
