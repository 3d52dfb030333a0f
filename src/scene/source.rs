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

    /// Parses the text into a serde type, turning a TOML or schema error into a located one-line error.
    pub fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, Error> {
        toml::from_str(&self.text).map_err(|e| {
            let line = e.span().map_or(1, |s| self.line_of(&s));
            let message = one_line(e.message());
            Error::Config {
                file: self.name.clone(),
                line,
                key: key_in_message(&message)
                    .or_else(|| e.span().and_then(|s| self.key_on_line(&s)))
                    .map(|key| self.qualify(line, key))
                    .unwrap_or_else(|| "toml".to_string()),
                message,
            }
        })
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

    /// The key assigned on the line holding `span` (`key = value`), if that line has one.
    fn key_on_line(&self, span: &Range<usize>) -> Option<String> {
        let line = self.text.lines().nth(self.line_of(span) - 1)?;
        let key = line.split_once('=')?.0.trim();
        (!key.is_empty() && !key.starts_with('#')).then(|| key.to_string())
    }
}

/// serde names a bad key in backticks ("unknown field `foo`"); pull it out so the error names it.
fn key_in_message(message: &str) -> Option<String> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(message[start..start + len].to_string())
}
