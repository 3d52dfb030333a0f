//! Reading input files, bounded. Every file the engine reads goes through here or through
//! [`open_input`]: only regular files (a FIFO would block forever, `/dev/zero` never ends), at
//! most a stated size, said in the error. Sizes declared inside a file (an image's width and
//! height) are checked against the [`memory_budget`] with [`check_budget`] before anything is
//! allocated for them.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// The default [`memory_budget`]: 8 GiB.
pub const MEMORY_BUDGET: u64 = 8 << 30;

/// The most memory one allocation driven by an input may take (a basis, a map, an image):
/// `RELIGHT_MEMORY_BUDGET` when it is set to a size (bytes, or a number with a `K`, `M` or `G`
/// suffix, binary units), else [`MEMORY_BUDGET`]. Read once per process.
pub fn memory_budget() -> u64 {
    *BUDGET.get_or_init(|| match std::env::var("RELIGHT_MEMORY_BUDGET") {
        Err(_) => MEMORY_BUDGET,
        Ok(text) => parse_size(&text).unwrap_or_else(|| {
            super::warn(&format!(
                "RELIGHT_MEMORY_BUDGET '{text}' is not a size (e.g. 2G, 512M): using {}",
                size(MEMORY_BUDGET)
            ));
            MEMORY_BUDGET
        }),
    })
}

static BUDGET: std::sync::OnceLock<u64> = std::sync::OnceLock::new();

/// Sets the [`memory_budget`] for this process, if nothing has read it yet; returns whether it
/// took effect. (The fuzz drivers lower it below what their allocator allows.)
pub fn set_memory_budget(bytes: u64) -> bool {
    BUDGET.set(bytes).is_ok()
}

/// `512M`, `2G`, `4096`: a positive size in bytes.
fn parse_size(text: &str) -> Option<u64> {
    let text = text.trim();
    let (number, shift) = match text.char_indices().last()? {
        (i, 'K' | 'k') => (&text[..i], 10),
        (i, 'M' | 'm') => (&text[..i], 20),
        (i, 'G' | 'g') => (&text[..i], 30),
        _ => (text, 0),
    };
    let n: u64 = number.trim().parse().ok()?;
    (n > 0).then(|| n.checked_mul(1 << shift)).flatten()
}

/// The largest text input (scene, lighting, sweep, trade CSV): far beyond any hand-written file.
pub const TEXT_CAP: u64 = 64 << 20;

/// The largest binary input (OBJ mesh, environment map, basis, MERL table).
pub const BINARY_CAP: u64 = 4 << 30;

/// `what` (e.g. "scene") opened for reading, if `path` is a regular file of at most `cap` bytes;
/// also returns its size.
pub fn open_input(path: &Path, what: &str, cap: u64) -> Result<(File, u64)> {
    let meta = std::fs::metadata(path)
        .map_err(|e| Error::file(path, format!("cannot read {what}: {e}")))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(Error::file(
            path,
            format!("cannot read {what}: it is {kind}"),
        ));
    }
    if meta.len() > cap {
        return Err(Error::file(
            path,
            format!(
                "cannot read {what}: it is {}, more than the {} a {what} may be",
                size(meta.len()),
                size(cap)
            ),
        ));
    }
    let file =
        File::open(path).map_err(|e| Error::file(path, format!("cannot read {what}: {e}")))?;
    Ok((file, meta.len()))
}

/// The bytes of `what` at `path` (see [`open_input`]). A file that grows past `cap` while it is
/// read is refused too.
pub fn read_input(path: &Path, what: &str, cap: u64) -> Result<Vec<u8>> {
    let (file, len) = open_input(path, what, cap)?;
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::file(path, format!("cannot read {what}: {e}")))?;
    if bytes.len() as u64 > cap {
        return Err(Error::file(
            path,
            format!("cannot read {what}: it grew past {} while read", size(cap)),
        ));
    }
    Ok(bytes)
}

/// The UTF-8 text of `what` at `path`, at most [`TEXT_CAP`] bytes.
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    let bytes = read_input(path, what, TEXT_CAP)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::file(
            path,
            format!(
                "cannot read {what}: not UTF-8 text (byte {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// Checks that `bytes` for `what` (which names the sizes, e.g. "a 200000×100000 map") fit in
/// the [`memory_budget`].
pub fn check_budget(origin: &str, what: &str, bytes: u128) -> Result<()> {
    let budget = memory_budget();
    if bytes > budget as u128 {
        return Err(Error::Invalid(format!(
            "{origin}: {what} needs {}, over the memory budget of {}",
            size(bytes),
            size(budget)
        )));
    }
    Ok(())
}

/// A byte count in the largest binary unit that keeps it ≥ 1, e.g. `64 MiB`, `223.5 GiB`.
pub fn size(bytes: impl Into<u128>) -> String {
    let bytes: u128 = bytes.into();
    const UNITS: [&str; 8] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB", "ZiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else if value.fract() == 0.0 {
        format!("{value} {}", UNITS[unit])
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_in_binary_units() {
        assert_eq!(size(200u64), "200 bytes");
        assert_eq!(size(64u64 << 20), "64 MiB");
        assert_eq!(size(3u64 << 29), "1.5 GiB");
        assert_eq!(size(1u128 << 70), "1 ZiB");
        assert_eq!(parse_size("512M"), Some(512 << 20));
        assert_eq!(parse_size("2G"), Some(2 << 30));
        assert_eq!(parse_size("4096"), Some(4096));
        assert_eq!(parse_size("0"), None);
        assert_eq!(parse_size("lots"), None);
    }
}
