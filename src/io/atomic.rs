//! Atomic writes: write a temporary file beside the target, then rename it over the target.
//! A failure at any point removes the temporary file, so no partial output is ever left; so does
//! an interruption (SIGINT, SIGTERM, SIGHUP) once [`remove_temporaries_on_interrupt`] is set up:
//! every temporary in flight is registered, and the handler removes them all before exiting.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// The temporaries being written. A temporary is created and registered under this lock, and the
/// interrupt handler holds it until the process exits, so none can appear after the clean-up.
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The exit status after an interruption (128 + SIGINT, as shells report it).
pub const INTERRUPTED_EXIT: i32 = 130;

/// Installs a handler for SIGINT, SIGTERM and SIGHUP that removes every temporary file in flight,
/// says so on stderr in one line and exits with [`INTERRUPTED_EXIT`]. Call once, early (the
/// command line does); a second call is an error.
pub fn remove_temporaries_on_interrupt() -> Result<()> {
    ctrlc::set_handler(|| {
        let in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
        if let (Some(message), true) = (STOP_MESSAGE.get(), in_flight.is_empty()) {
            eprintln!("{message}");
            std::process::exit(0);
        }
        for temp in in_flight.iter() {
            let _ = std::fs::remove_file(temp);
        }
        eprintln!(
            "error: interrupted; removed {} unfinished output file(s)",
            in_flight.len()
        );
        std::process::exit(INTERRUPTED_EXIT);
    })
    .map_err(|e| Error::Invalid(format!("cannot install the interrupt handler: {e}")))
}

/// What a program that is stopped by an interruption (a server) prints, set by
/// [`stop_on_interrupt`].
static STOP_MESSAGE: OnceLock<&'static str> = OnceLock::new();

/// Makes an interruption the normal way to stop, as for a server: with no output file in
/// flight, the handler of [`remove_temporaries_on_interrupt`] prints `message` and exits 0.
pub fn stop_on_interrupt(message: &'static str) {
    let _ = STOP_MESSAGE.set(message);
}

/// Creates and registers the temporary `temp` (see [`IN_FLIGHT`]).
fn create_registered(temp: &Path, path: &Path) -> Result<File> {
    let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    let file =
        File::create(temp).map_err(|e| Error::file(path, format!("cannot create output: {e}")))?;
    in_flight.push(temp.to_path_buf());
    Ok(file)
}

fn unregister(temp: &Path) {
    let mut in_flight = IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner());
    in_flight.retain(|t| t != temp);
}

/// Writes `path` through `fill`, atomically.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let temp = temp_path(path)?;
    let result = (|| {
        let file = create_registered(&temp, path)?;
        let mut writer = BufWriter::new(file);
        fill(&mut writer)?;
        writer
            .flush()
            .map_err(|e| Error::file(path, format!("cannot write output: {e}")))?;
        let file = writer
            .into_inner()
            .map_err(|e| Error::file(path, format!("cannot write output: {e}")))?;
        file.sync_all()
            .map_err(|e| Error::file(path, format!("cannot write output: {e}")))?;
        std::fs::rename(&temp, path)
            .map_err(|e| Error::file(path, format!("cannot move output into place: {e}")))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    unregister(&temp);
    result
}

fn temp_path(path: &Path) -> Result<PathBuf> {
    let name = path
        .file_name()
        .ok_or_else(|| Error::file(path, "output path has no file name"))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(Error::file(
            path,
            format!("output folder '{}' does not exist", dir.display()),
        ));
    }
    Ok(dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        let result = write_atomic(&target, |w| {
            w.write_all(b"partial").unwrap();
            Err(Error::Invalid("simulated failure".into()))
        });
        assert!(result.is_err());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "no target and no temporary left"
        );
    }

    #[test]
    fn success_replaces_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        std::fs::write(&target, b"old").unwrap();
        write_atomic(&target, |w| {
            w.write_all(b"new").map_err(|e| Error::file(&target, e))
        })
        .unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
