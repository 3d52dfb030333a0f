//! The crate's error type: every failure a user can cause is one line naming what is wrong and where.

use std::path::Path;

/// Everything that can go wrong in the library. `Display` is a single line fit for a CLI.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad value or key in a TOML file (scene or lighting), located by file, line and key.
    #[error("{file}:{line}: `{key}`: {message}")]
    Config {
        file: String,
        line: usize,
        key: String,
        message: String,
    },
    /// A file that cannot be read, written or decoded.
    #[error("{path}: {message}")]
    File { path: String, message: String },
    /// A request that does not fit the data it is applied to (wrong buffer size, unknown term, …).
    #[error("{0}")]
    Invalid(String),
}

/// Shorthand for results in this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A file error; `message` is flattened to one line.
    pub fn file(path: &Path, message: impl std::fmt::Display) -> Self {
        Error::File {
            path: path.display().to_string(),
            message: one_line(&message.to_string()),
        }
    }
}

/// A number as a person reads it in a message: Rust's shortest round-trip form for ordinary
/// magnitudes, scientific notation outside 1e-4 ≤ |x| < 1e16 (`1e308`, not 309 digits).
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Collapses a multi-line message (serde and io errors can span lines) into one line.
pub fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}
