//! The crate's error type: every failure a user can cause is one line naming what is wrong and where.

use std::path::Path;

/// Everything that can go wrong in the library. `Display` is a single line fit for a CLI: control
/// characters that user input brings into a message (a light name with a newline) are escaped.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad value or key in a TOML file (scene or lighting), located by file, line and key.
    #[error("{}:{line}: `{}`: {}", printable(.file), printable(.key), printable(.message))]
    Config {
        file: String,
        line: usize,
        key: String,
        message: String,
    },
    /// A file that cannot be read, written or decoded.
    #[error("{}: {}", printable(.path), printable(.message))]
    File { path: String, message: String },
    /// A request that does not fit the data it is applied to (wrong buffer size, unknown term, …).
    #[error("{}", printable(.0))]
    Invalid(String),
}

/// `text` with control characters escaped as Rust does (`\n`, `\u{1b}`), so that it stays on
/// one line whatever a user's input held.
pub fn printable(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn user_text_with_control_characters_stays_on_one_line() {
        let e = Error::Invalid("no light named 'a\nb\u{1b}'".into());
        assert_eq!(e.to_string(), "no light named 'a\\nb\\u{1b}'");
        let e = Error::Config {
            file: "l.toml".into(),
            line: 2,
            key: "light.a\nb".into(),
            message: "unknown".into(),
        };
        assert_eq!(e.to_string(), "l.toml:2: `light.a\\nb`: unknown");
        assert_eq!(short(1e308), "1e308");
        assert_eq!(short(0.25), "0.25");
    }
}
