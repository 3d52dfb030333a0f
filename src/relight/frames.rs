//! A sweep's frames as files: every frame of a [`SweepFile`] relit into one reused image and
//! written to `DIR/frame_<i:04>.<format>` (each file atomically). A failure part-way says how
//! many frames were written, so a caller never mistakes a partial folder for a finished one.

use super::Relighter;
use crate::basis::Precision;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::io::save_image;
use crate::lighting::Rig;
use crate::render::Progress;
use crate::scene::SweepFile;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What [`write_frames`] did.
#[derive(Clone, Debug)]
pub struct FramesWritten {
    pub files: Vec<PathBuf>,
    /// Time spent relighting alone (no file writing).
    pub relighting: Duration,
    /// Time for everything, file writing included.
    pub total: Duration,
    pub precision: Precision,
}

/// The file of frame `i` of `file` in `dir`.
pub fn frame_path(dir: &Path, file: &SweepFile, i: usize) -> PathBuf {
    dir.join(format!("frame_{i:04}.{}", file.format))
}

/// Relights every frame of `file` from `base` (the basis' own rig, usually) and writes it into
/// `dir` (created if missing); `progress` counts frames.
pub fn write_frames(
    relighter: &Relighter,
    base: &Rig,
    file: &SweepFile,
    dir: &Path,
    progress: &dyn Progress,
) -> Result<FramesWritten> {
    // Every frame varies the same parameter: if frame 0's rig is valid, all are.
    file.sweep.rig(base, 0)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::file(dir, format!("cannot create output folder: {e}")))?;
    let frames = file.sweep.frames;
    progress.start(frames as u64);
    let basis = relighter.basis();
    let mut image = Image::new(basis.meta.width, basis.meta.height);
    let (start, mut relighting) = (Instant::now(), Duration::ZERO);
    let mut files = Vec::with_capacity(frames);
    for (i, rig) in file.sweep.rigs(base).enumerate() {
        let path = frame_path(dir, file, i);
        let written = |e: Error| {
            Error::file(
                dir,
                format!("stopped after writing {i} of {frames} frames: {e}"),
            )
        };
        let t = Instant::now();
        relighter
            .relight_rig_into(&rig.map_err(written)?, &mut image)
            .map_err(written)?;
        relighting += t.elapsed();
        save_image(&image, &path, file.exposure).map_err(written)?;
        files.push(path);
        progress.advance(1);
    }
    Ok(FramesWritten {
        files,
        relighting,
        total: start.elapsed(),
        precision: relighter.precision(),
    })
}
