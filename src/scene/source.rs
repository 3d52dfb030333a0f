//! A TOML source text with its name, so that errors can name the file and the line of a key.

use crate::error::{one_line, Error};
use std::ops::Range;

/// The text of a TOML file and the name it is reported under.
pub struct Source {
    pub name: String,
    pub text: String,
}

impl Source {
    /// The 1-based line on which byte offset `span.start` lies.
    pub fn line_of(&self, span: &Range<usize>) -> usize {
        let end = span.start.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// An error located at `span`, about `key`.
    pub fn error(&self, span: &Range<usize>, key: &str, message: impl Into<String>) -> Error {
        Error::Config {
            file: self.name.clone(),
            line: self.line_of(span),
            key: key.to_string(),
            message: message.into(),
        }
    }

    /// Parses the text into a serde type, turning a TOML or schema error into a located one-line
    /// error: a syntax error is reported as such (its key is `toml syntax`), a schema error names
    /// the full key (`environment.rotation.degrees`), never a value or a token, and no internal
    /// type name.
    pub fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, Error> {
        if let Err(e) = self.text.parse::<toml::Table>() {
            let line = e.span().map_or(1, |s| self.line_of(&s));
            return Err(self.config(line, "toml syntax".to_string(), e.message()));
        }
        toml::from_str(&self.text).map_err(|e| {
            let line = e.span().map_or(1, |s| self.line_of(&s));
            let message = readable(e.message());
            let on_line = e.span().and_then(|s| self.key_on_line(&s));
            let key = match (field_in_message(&message), on_line) {
                // A field of an inline table (`rotation = { axis = … }`) belongs under its key.
                (Some(field), Some((key, true))) => Some(format!("{key}.{field}")),
                (Some(field), _) => Some(field),
                (None, on_line) => on_line.map(|(key, _)| key),
            };
            let key = key.map_or_else(|| "toml".to_string(), |key| self.qualify(line, key));
            self.config(line, key, &message)
        })
    }

    fn config(&self, line: usize, key: String, message: &str) -> Error {
        Error::Config {
            file: self.name.clone(),
            line,
            key,
            message: one_line(message),
        }
    }
}

impl Source {
    /// `key` prefixed with the table that holds `line`: `shape[2].radiuss`, `light.key.colour`.
    /// A key on a table header line itself (an unknown table) stays bare.
    fn qualify(&self, line: usize, key: String) -> String {
        let mut table = String::new();
        let mut counts = std::collections::HashMap::<String, usize>::new();
        for (i, text) in self.text.lines().take(line).enumerate() {
            let text = text.trim();
            let header = if let Some(name) =
                text.strip_prefix("[[").and_then(|t| t.split("]]").next())
            {
                let n = counts.entry(name.trim().to_string()).or_insert(0);
                *n += 1;
                format!("{}[{}]", name.trim(), *n - 1)
            } else if let Some(name) = text.strip_prefix('[').and_then(|t| t.split(']').next()) {
                name.trim().to_string()
            } else {
                continue;
            };
            if i + 1 == line {
                return key;
            }
            table = header;
        }
        if table.is_empty() {
            key
        } else {
            format!("{table}.{key}")
        }
    }

    /// The key assigned on the line holding `span` (`key = value`), if that line has one, and
    /// whether its value is an inline table.
    fn key_on_line(&self, span: &Range<usize>) -> Option<(String, bool)> {
        let line = self.text.lines().nth(self.line_of(span) - 1)?;
        let (key, value) = line.split_once('=')?;
        let key = key.trim();
        let valid = !key.is_empty()
            && key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.\"'".contains(c));
        valid.then(|| (key.to_string(), value.trim_start().starts_with('{')))
    }
}

/// The field a schema error is about: serde names it in backticks after "unknown field",
/// "missing field" or "duplicate field" (other backticked text is a value, not a key).
fn field_in_message(message: &str) -> Option<String> {
    [
        "unknown field `",
        "missing field `",
        "duplicate field `",
        "duplicate key `",
    ]
    .iter()
    .find_map(|prefix| {
        let start = message.find(prefix)? + prefix.len();
        let len = message[start..].find('`')?;
        Some(message[start..start + len].to_string())
    })
}

/// serde's message without the engine's internal type names: `struct RawRotation` reads as
/// "a table", `enum Raw…` as "one of the accepted values".
fn readable(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find(" Raw") {
        let (head, tail) = rest.split_at(i);
        let kind = ["struct", "enum"].into_iter().find(|k| head.ends_with(k));
        let name_len = tail[1..]
            .find(|c: char| !c.is_ascii_alphanumeric())
            .map_or(tail.len() - 1, |n| n);
        match kind {
            Some(kind) => {
                out.push_str(&head[..head.len() - kind.len()]);
                out.push_str(if kind == "struct" {
                    "a table"
                } else {
                    "one of the accepted values"
                });
            }
            None => {
                out.push_str(head);
                out.push_str(&tail[..1 + name_len]);
            }
        }
        rest = &tail[1 + name_len..];
    }
    out.push_str(rest);
    out
}
