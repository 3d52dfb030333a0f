//! Value checks shared by the scene's table validators: each names the key and the line.

use super::raw::{Vec3Raw, S};
use super::Source;
use crate::error::{short, Error, Result};
use glam::Vec3;
use std::ops::Range;

pub(crate) struct Check<'a> {
    pub source: &'a Source,
}

/// A key that is present in a raw table, with its span.
pub(crate) type Present = (&'static str, Range<usize>);

pub(crate) fn present<T>(key: &'static str, value: &Option<S<T>>) -> Option<Present> {
    value.as_ref().map(|v| (key, v.span()))
}

/// One table of an array being checked (`[[material]]`, `[[shape]]`, `[[light]]`): its span,
/// the `kind[i]` prefix of its keys and its raw fields.
pub(crate) struct Table<'a, R> {
    pub span: Range<usize>,
    pub prefix: String,
    pub raw: &'a R,
}

impl<'a, R> Table<'a, R> {
    /// Table `raw`, its keys named `prefix.<key>`.
    pub(crate) fn new(raw: &'a S<R>, prefix: String) -> Self {
        Table {
            span: raw.span(),
            prefix,
            raw: raw.get_ref(),
        }
    }

    /// The full name of key `k` of this table.
    pub(crate) fn key(&self, k: &str) -> String {
        format!("{}.{k}", self.prefix)
    }

    /// Where `value` is in the file, or the whole table where it is absent (a default).
    pub(crate) fn span_of<T>(&self, value: &Option<S<T>>) -> Range<usize> {
        value.as_ref().map_or(self.span.clone(), |v| v.span())
    }
}

impl Check<'_> {
    pub(crate) fn error(
        &self,
        span: &Range<usize>,
        key: &str,
        message: impl Into<String>,
    ) -> Error {
        self.source.error(span, key, message)
    }

    pub(crate) fn required<'v, T>(
        &self,
        value: &'v Option<S<T>>,
        table: &Range<usize>,
        key: &str,
    ) -> Result<&'v S<T>> {
        value
            .as_ref()
            .ok_or_else(|| self.error(table, key, "missing required key"))
    }

    /// Rejects keys that exist in the raw struct but do not belong to this `type`.
    pub(crate) fn only(
        &self,
        prefix: &str,
        keys: &[Option<Present>],
        allowed: &[&str],
        what: &str,
    ) -> Result<()> {
        for (key, span) in keys.iter().flatten() {
            if !allowed.contains(key) {
                return Err(self.error(
                    span,
                    &format!("{prefix}.{key}"),
                    format!("not a key of {what} (it takes {})", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }

    pub(crate) fn finite(&self, value: &S<f64>, key: &str) -> Result<f32> {
        let v = *value.get_ref();
        if !v.is_finite() {
            return Err(self.error(
                &value.span(),
                key,
                format!("must be a finite number, got {}", short(v)),
            ));
        }
        if v.abs() > f32::MAX as f64 {
            return Err(self.error(
                &value.span(),
                key,
                format!("{} is out of the f32 range (±3.4e38)", short(v)),
            ));
        }
        Ok(v as f32)
    }

    pub(crate) fn non_negative(&self, value: &S<f64>, key: &str) -> Result<f32> {
        let v = self.finite(value, key)?;
        if v < 0.0 {
            return Err(self.error(
                &value.span(),
                key,
                format!("must not be negative, got {}", short(v as f64)),
            ));
        }
        Ok(v)
    }

    /// A number in `[0, max]`; above `max` the error reads "must be at most {max}{unit}".
    pub(crate) fn non_negative_at_most(
        &self,
        value: &S<f64>,
        key: &str,
        max: f32,
        unit: &str,
    ) -> Result<f32> {
        let v = self.non_negative(value, key)?;
        if v > max {
            return Err(self.error(
                &value.span(),
                key,
                format!("must be at most {max}{unit}, got {}", short(v as f64)),
            ));
        }
        Ok(v)
    }

    pub(crate) fn vec3(&self, value: &S<Vec3Raw>, key: &str) -> Result<Vec3> {
        let [x, y, z] = value.get_ref().0;
        let mut out = [0.0f32; 3];
        for (o, v) in out.iter_mut().zip([x, y, z]) {
            *o = self.finite(&S::new(value.span(), v), key)?;
        }
        Ok(Vec3::from(out))
    }

    pub(crate) fn color(&self, value: &S<Vec3Raw>, key: &str) -> Result<Vec3> {
        self.non_negative_vec3(value, key, "colour components")
    }

    pub(crate) fn non_negative_vec3(
        &self,
        value: &S<Vec3Raw>,
        key: &str,
        what: &str,
    ) -> Result<Vec3> {
        let c = self.vec3(value, key)?;
        if c.min_element() < 0.0 {
            return Err(self.error(
                &value.span(),
                key,
                format!(
                    "{what} must not be negative, got [{}, {}, {}]",
                    short(c.x as f64),
                    short(c.y as f64),
                    short(c.z as f64)
                ),
            ));
        }
        Ok(c)
    }

    /// A non-zero vector (not necessarily unit in the file); returned as given.
    pub(crate) fn nonzero(&self, value: &S<Vec3Raw>, key: &str) -> Result<Vec3> {
        let v = self.vec3(value, key)?;
        if v.length_squared() == 0.0 || !v.length_squared().is_finite() {
            return Err(self.error(
                &value.span(),
                key,
                "must be a non-zero vector of finite length",
            ));
        }
        Ok(v)
    }

    pub(crate) fn count(&self, value: &S<i64>, key: &str, min: i64, max: i64) -> Result<u32> {
        let v = *value.get_ref();
        if v < min || v > max {
            return Err(self.error(
                &value.span(),
                key,
                format!("must be between {min} and {max}, got {v}"),
            ));
        }
        Ok(v as u32)
    }
}
