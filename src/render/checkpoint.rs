//! Per-tile checkpoints, for `render --resume`: every finished tile is written to its own file
//! in a folder beside the output, atomically (a temporary renamed into place), so a killed
//! render leaves only whole tiles; a resumed render reads them back instead of rendering them
//! again. The values are the tile's f32 pixel floats exactly as rendered, so a resumed render
//! equals an uninterrupted one bit for bit. The folder is removed once the output is written.
//!
//! A tile file: the 8 bytes `RLTILE1\n`, the render's fingerprint (u64, little-endian),
//! `x0`, `y0`, `width`, `height` and the floats per pixel (u32 each), then the values (f32).

use super::basis_render::Tile;
use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"RLTILE1\n";
const HEADER_BYTES: usize = 8 + 8 + 5 * 4;

/// The checkpoint folder of one render.
pub struct Checkpoints {
    dir: PathBuf,
    fingerprint: u64,
    floats_per_pixel: usize,
}

impl Checkpoints {
    /// The folder `dir` (created if missing) for a render of `fingerprint` whose pixels hold
    /// `floats_per_pixel` floats.
    pub fn open(dir: &Path, fingerprint: u64, floats_per_pixel: usize) -> Result<Self> {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::file(dir, format!("cannot create the checkpoint folder: {e}")))?;
        let checkpoints = Checkpoints {
            dir: dir.to_path_buf(),
            fingerprint,
            floats_per_pixel,
        };
        checkpoints.check_all()?;
        Ok(checkpoints)
    }

    /// Refuses the folder before anything is rendered if any tile in it belongs to another
    /// render (so that a refused run writes no tile of its own there either).
    fn check_all(&self) -> Result<()> {
        let entries = std::fs::read_dir(&self.dir).map_err(|e| {
            Error::file(&self.dir, format!("cannot read the checkpoint folder: {e}"))
        })?;
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if !(name.starts_with("tile_") && name.ends_with(".bin")) {
                continue;
            }
            let path = entry.path();
            let mut header = [0u8; 16];
            let read = std::fs::File::open(&path)
                .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut header));
            let ours = read.is_ok()
                && &header[..8] == MAGIC
                && u64::from_le_bytes(header[8..16].try_into().expect("8 bytes"))
                    == self.fingerprint;
            if !ours {
                return Err(self.refusal(
                    &path,
                    "this checkpoint was written by a render of another scene or other settings",
                ));
            }
        }
        Ok(())
    }

    /// The error for a checkpoint file that cannot be used.
    fn refusal(&self, path: &Path, why: &str) -> Error {
        Error::file(
            path,
            format!("{why}; delete {} to render afresh", self.dir.display()),
        )
    }

    fn path(&self, x0: u32, y0: u32) -> PathBuf {
        self.dir.join(format!("tile_{x0}_{y0}.bin"))
    }

    /// The tile at (x0, y0) of `width` × `height` pixels if an earlier run finished it; an
    /// error if its file belongs to another render or is damaged.
    pub fn load(&self, x0: u32, y0: u32, width: u32, height: u32) -> Result<Option<Tile>> {
        let path = self.path(x0, y0);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::file(&path, format!("cannot read checkpoint: {e}"))),
        };
        let bad = |why: &str| {
            Error::file(
                &path,
                format!("{why}; delete {} to render afresh", self.dir.display()),
            )
        };
        if bytes.len() < HEADER_BYTES || &bytes[..8] != MAGIC {
            return Err(bad("not a relight tile checkpoint"));
        }
        let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
        let fingerprint = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
        if fingerprint != self.fingerprint {
            return Err(bad(
                "this checkpoint was written by a render of another scene or other settings",
            ));
        }
        let header = [u32_at(16), u32_at(20), u32_at(24), u32_at(28), u32_at(32)];
        if header != [x0, y0, width, height, self.floats_per_pixel as u32] {
            return Err(bad("this checkpoint holds another tile"));
        }
        let n = (width * height) as usize * self.floats_per_pixel;
        if bytes.len() != HEADER_BYTES + 4 * n {
            return Err(bad("this checkpoint is truncated"));
        }
        let values = bytes[HEADER_BYTES..]
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")))
            .collect();
        Ok(Some(Tile {
            x0,
            y0,
            width,
            values,
        }))
    }

    /// Writes a finished tile, atomically.
    pub fn save(&self, tile: &Tile) -> Result<()> {
        let height = (tile.values.len() / self.floats_per_pixel) as u32 / tile.width;
        let path = self.path(tile.x0, tile.y0);
        crate::io::write_atomic(&path, |w| {
            let mut bytes = Vec::with_capacity(HEADER_BYTES + 4 * tile.values.len());
            bytes.extend_from_slice(MAGIC);
            bytes.extend_from_slice(&self.fingerprint.to_le_bytes());
            for v in [
                tile.x0,
                tile.y0,
                tile.width,
                height,
                self.floats_per_pixel as u32,
            ] {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
            for v in &tile.values {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
            w.write_all(&bytes)
                .map_err(|e| Error::file(&path, format!("cannot write checkpoint: {e}")))
        })
    }
}
