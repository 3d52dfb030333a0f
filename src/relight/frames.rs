//! A sweep's frames as files: every frame of a [`SweepFile`] relit and written to
//! `DIR/frame_<i:04>.<format>` (each file atomically). A failure part-way says how many frames
//! were written, so a caller never mistakes a partial folder for a finished one.
//!
//! Writing a frame (encoding it, then the file's `fsync`, which waits on the disk) overlaps
//! relighting the next: a writer thread takes the frames in order, and two images go back and
//! forth between it and the relighting loop, so no frame is allocated after the first two.

use super::Relighter;
use crate::basis::Precision;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::io::save_image;
use crate::lighting::Rig;
use crate::render::Progress;
use crate::scene::SweepFile;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, sync_channel};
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
/// `dir` (created if missing); `progress` counts frames written. Frames are written in order,
/// and none after one that fails.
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
    let (width, height) = (basis.meta.width, basis.meta.height);
    let stopped = |written: usize, e: Error| {
        Error::file(
            dir,
            format!("stopped after writing {written} of {frames} frames: {e}"),
        )
    };
    let start = Instant::now();
    let (relighting, files, error) = std::thread::scope(|scope| {
        // Relit frames to the writer, and written ones back: two images in all.
        let (to_writer, relit) = sync_channel::<(usize, Image)>(1);
        let (to_relight, spare) = channel::<Image>();
        for _ in 0..2 {
            to_relight
                .send(Image::new(width, height))
                .expect("the receiver is alive");
        }
        let writer = scope.spawn(move || {
            let mut files = Vec::with_capacity(frames);
            for (i, image) in relit {
                let path = frame_path(dir, file, i);
                if let Err(e) = save_image(&image, &path, file.exposure) {
                    return (files, Some(e));
                }
                files.push(path);
                progress.advance(1);
                // The loop may have stopped already: then the image is not needed.
                let _ = to_relight.send(image);
            }
            (files, None)
        });
        let mut relighting = Duration::ZERO;
        let mut failed = None;
        for (i, rig) in file.sweep.rigs(base).enumerate() {
            // No spare image: the writer has stopped, and says why below.
            let Ok(mut image) = spare.recv() else {
                break;
            };
            let t = Instant::now();
            let relit = rig.and_then(|rig| relighter.relight_rig_into(&rig, &mut image));
            relighting += t.elapsed();
            if let Err(e) = relit {
                failed = Some(e);
                break;
            }
            if to_writer.send((i, image)).is_err() {
                break;
            }
        }
        // The writer finishes the frames sent to it, then ends.
        drop(to_writer);
        let (files, write_error) = writer.join().expect("the frame writer does not panic");
        (relighting, files, write_error.or(failed))
    });
    if let Some(e) = error {
        return Err(stopped(files.len(), e));
    }
    Ok(FramesWritten {
        files,
        relighting,
        total: start.elapsed(),
        precision: relighter.precision(),
    })
}
