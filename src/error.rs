//! The one error type of the library.

use std::path::PathBuf;

/// Everything that can go wrong in phpush, with enough context to act on it.
///
/// Outcomes that are not errors (a plan that ran out of budget, an infeasible
/// scene) are reported through statuses, never through this type.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A file was read but its content is not valid.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file involved.
        path: PathBuf,
        /// What is wrong, in words a user can act on.
        message: String,
    },
    /// Input that did not come from a file (arguments, in-memory values) is not valid.
    #[error("{0}")]
    Input(String),
    /// A simulator backend failed in a way its caller must handle.
    #[error("simulator: {0}")]
    Simulator(String),
}

impl Error {
    /// Builds an [`Error::Invalid`] for `path`.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Invalid {
            path: path.into(),
            message: message.into(),
        }
    }

    /// Builds an [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `v` as a message shows it: in exponent form where plain digits would run
/// to dozens (1e308 is "1e308", not 309 digits).
pub fn readable(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
