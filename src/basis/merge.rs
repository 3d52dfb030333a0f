//! Merging the shards of a sharded render (`relight merge`): every shard holds the tiles it
//! owns ([`Shard::owns`]) and zeros elsewhere; the merge copies each shard's own tiles into
//! one basis, which equals a single render of the same scene and seed bit for bit. It refuses
//! a part that is not a shard, a shard of another render (its fingerprint differs: another
//! scene, other settings or another relight version), a shard given twice and a missing one,
//! naming the files.

use super::shard::{tile_of, Shard, TILE};
use super::BasisSet;
use crate::error::{Error, Result};
use ndarray::s;

/// A merge in progress: the first shard's basis, and which shard came from which file.
pub struct Merger {
    basis: BasisSet,
    fingerprint: u64,
    count: u32,
    first: String,
    from: Vec<Option<String>>,
}

/// The shard and fingerprint of a part, or why it is not one.
fn shard_of(name: &str, part: &BasisSet) -> Result<(Shard, u64)> {
    match (part.meta.shard, part.meta.fingerprint, &part.mixing) {
        (_, _, Some(_)) => Err(Error::Invalid(format!(
            "{name}: a compressed basis, not a shard (merge the shards, then compress)"
        ))),
        (Some(shard), Some(f), None) => Ok((shard, f)),
        _ => Err(Error::Invalid(format!(
            "{name}: not a shard of a sharded render (it has no relight.shard attribute)"
        ))),
    }
}

impl Merger {
    /// Starts a merge with the part `part`, read from `name`.
    pub fn new(name: &str, part: BasisSet) -> Result<Merger> {
        let (shard, fingerprint) = shard_of(name, &part)?;
        let mut from = vec![None; shard.count as usize];
        from[shard.index as usize] = Some(name.to_string());
        Ok(Merger {
            basis: part,
            fingerprint,
            count: shard.count,
            first: name.to_string(),
            from,
        })
    }

    /// Adds the part `part`, read from `name`: its own tiles replace the zeros.
    pub fn add(&mut self, name: &str, part: BasisSet) -> Result<()> {
        let (shard, fingerprint) = shard_of(name, &part)?;
        let first = &self.first;
        let differs = |what: &str| {
            Error::Invalid(format!(
                "{name}: a shard of another render than {first} ({what} differ)"
            ))
        };
        if shard.count != self.count {
            return Err(Error::Invalid(format!(
                "{name}: shard {shard} of {} shards, but {first} is one of {}",
                shard.count, self.count
            )));
        }
        let (a, b) = (&self.basis.meta, &part.meta);
        if (a.width, a.height, a.spp, a.view_rays, a.seed)
            != (b.width, b.height, b.spp, b.view_rays, b.seed)
        {
            return Err(differs("size, spp, view rays or seed"));
        }
        if self.basis.terms != part.terms {
            return Err(differs("the terms"));
        }
        if fingerprint != self.fingerprint {
            return Err(differs("the scene, its settings or the relight version"));
        }
        if let Some(earlier) = &self.from[shard.index as usize] {
            return Err(Error::Invalid(format!(
                "shard {shard} is given twice: {earlier} and {name}"
            )));
        }
        self.copy_tiles(&part, shard);
        if let (Some(into), Some(from)) = (&mut self.basis.wavelet, &part.wavelet) {
            let width = self.basis.meta.width;
            *into = into.merged(from, |p| {
                shard.owns(tile_of(p as u32 % width, p as u32 / width, width))
            });
        }
        self.from[shard.index as usize] = Some(name.to_string());
        Ok(())
    }

    /// Copies the tiles `shard` owns from `part`.
    fn copy_tiles(&mut self, part: &BasisSet, shard: Shard) {
        let (width, height) = (self.basis.meta.width, self.basis.meta.height);
        for y0 in (0..height).step_by(TILE as usize) {
            for x0 in (0..width).step_by(TILE as usize) {
                if !shard.owns(tile_of(x0, y0, width)) {
                    continue;
                }
                let (y1, x1) = (
                    (y0 + TILE).min(height) as usize,
                    (x0 + TILE).min(width) as usize,
                );
                let (y0, x0) = (y0 as usize, x0 as usize);
                let window = s![.., y0..y1, x0..x1, ..];
                self.basis
                    .data
                    .slice_mut(window)
                    .assign(&part.data.slice(window));
                if let (Some(into), Some(from)) = (&mut self.basis.background, &part.background) {
                    let window = s![y0..y1, x0..x1, ..];
                    into.directions
                        .slice_mut(window)
                        .assign(&from.directions.slice(window));
                    into.throughput
                        .slice_mut(window)
                        .assign(&from.throughput.slice(window));
                    if let (Some(into), Some(from)) = (&mut into.footprint, &from.footprint) {
                        into.slice_mut(window).assign(&from.slice(window));
                    }
                }
            }
        }
    }

    /// The merged basis, once every shard is in.
    pub fn finish(mut self) -> Result<BasisSet> {
        let missing: Vec<String> = (0..self.count)
            .filter(|&i| self.from[i as usize].is_none())
            .map(|i| format!("{i}/{}", self.count))
            .collect();
        if !missing.is_empty() {
            return Err(Error::Invalid(format!(
                "missing shard(s) {} ({} of {} given)",
                missing.join(", "),
                self.count as usize - missing.len(),
                self.count
            )));
        }
        self.basis.meta.shard = None;
        // As a whole render does: only now are the cross terms' images complete.
        Ok(self.basis.without_zero_crosses())
    }
}
