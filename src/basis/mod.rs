//! The basis: one image per term, with what is needed to relight it ([`Rig`] defaults and the
//! render settings), stored as an OpenEXR file with one named layer per term (`file/`);
//! optionally compressed to fewer component images and a mixing matrix (`compress.rs`); relit by
//! the weighted-sum kernel (`kernel.rs`, and `tiled.rs` for the tiled f16 copy a relighter
//! keeps); its images live in huge pages ([`crate::image::buffer`]).

mod compress;
mod file;
mod kernel;
mod merge;
mod shard;
mod tiled;
mod wavelet;

pub use crate::environment::WaveletSettings;
pub use compress::{
    compress, lighting_scales, relative_rmse, truncation_error, Decomposition, Mixing, Rank,
};
pub use file::{
    check_basis_path, Layout, Precision, MULTIPART_COMPRESSED_VERSION, MULTIPART_VERSION,
    SINGLE_PART_VERSION,
};
pub use kernel::{relight_into, BasisValue};
pub use merge::Merger;
pub use shard::{Shard, MAX_SHARDS, TILE};
pub use tiled::{relight_tiled_into, tile_f16, MAX_TERMS as TILED_MAX_TERMS};
pub use wavelet::{entry, index, select_largest, Entries, WaveletTransport};

use crate::error::{Error, Result};
use crate::image::Image;
use crate::lighting::{CubeLight, Rig, TermId, Weight};
use ndarray::{s, Array3, Array4, ArrayView3, CowArray, Ix3};
use rayon::prelude::*;
use std::borrow::Cow;
use std::path::Path;

/// Settings the basis was rendered with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BasisMeta {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// Camera rays per sample that saw emitters and the environment directly
    /// (`[render] view_rays`, resolved); 1 for files written before it existed.
    pub view_rays: u32,
    pub seed: u64,
    /// The render's fingerprint (`render::fingerprint`), for shards and checkpointed renders.
    pub fingerprint: Option<u64>,
    /// For one shard of a sharded render, which (the other tiles are zero); `None` for a
    /// whole basis.
    pub shard: Option<Shard>,
}

/// A rendered basis: `data[[k, y, x, c]]` is channel c of pixel (x, y) of term `terms[k]`, or,
/// for a compressed basis (`mixing` is `Some`), of component k (see [`compress()`]).
///
/// ```
/// use relight::{BasisSet, Image};
/// # let scene = relight::Scene::from_toml(r#"
/// # [render]
/// # width = 8
/// # height = 6
/// # spp = 1
/// # [camera]
/// # position = [0.0, 0.0, 5.0]
/// # look_at = [0.0, 0.0, 0.0]
/// # [[material]]
/// # name = "chalk"
/// # type = "lambert"
/// # albedo = [0.8, 0.8, 0.8]
/// # [[shape]]
/// # type = "sphere"
/// # center = [0.0, 0.0, 0.0]
/// # radius = 1.0
/// # material = "chalk"
/// # [[light]]
/// # name = "key"
/// # type = "point"
/// # position = [2.0, 2.0, 2.0]
/// # intensity = 10.0
/// # "#, "doc.toml", ".")?;
/// let plan = relight::Plan::new(&scene);
/// let basis = relight::render_basis(&scene, &plan, &relight::NoProgress)?;
/// let mut rig = basis.rig.clone();
/// rig.lights[0].intensity = 20.0; // twice the scene's key light
/// let mut image = Image::new(basis.meta.width, basis.meta.height);
/// basis.relight_into(&rig.weights(&basis.terms), &mut image)?;
/// # Ok::<(), relight::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct BasisSet {
    pub meta: BasisMeta,
    /// The scene's lighting: the default weights.
    pub rig: Rig,
    /// The K terms, in weight order: also for a compressed basis, whose `data` holds fewer images.
    pub terms: Vec<TermId>,
    /// K term images, or r component images when `mixing` is `Some`.
    pub data: Array4<f32>,
    /// The exact environment direction term, present when the scene has an environment.
    pub background: Option<Background>,
    /// How the K terms map to the r component images of a compressed basis; `None`: `data`
    /// holds one image per term.
    pub mixing: Option<Mixing>,
    /// The environment's transport on a cube map's Haar wavelets, for a scene whose
    /// environment uses `basis = "wavelet"` (it then has no SH terms); `None` otherwise.
    pub wavelet: Option<WaveletTransport>,
}

/// The environment direction term: camera rays that escape see the environment itself, at full
/// resolution rather than through SH. Per pixel, `directions` is the mean unit direction of the
/// escaping camera samples and `throughput` their fraction; the relit pixel gains
/// `throughput ⊙ L_env(direction)`, which is linear in the environment.
///
/// `footprint` (in R, G and B alike) is the half-width in radians of the square of directions
/// the pixel's escaping samples cover, `√(3/2)` times their RMS angular distance from the mean
/// (exact for samples spread uniformly over a square): the map is averaged over that square
/// rather than looked up at its centre, so that a sun inside a pixel counts by the share of the
/// pixel it covers, as `direct` counts it (see [`crate::environment::LatLong::box_average`]).
/// `None` in files written before it: the map is looked up at the mean direction.
#[derive(Clone, Debug, PartialEq)]
pub struct Background {
    pub directions: Array3<f32>,
    pub throughput: Array3<f32>,
    pub footprint: Option<Array3<f32>>,
}

/// Component weights gathered on the stack up to this rank (more allocate).
const STACK_RANK: usize = 128;

impl BasisSet {
    /// The image of term index `k` as (height, width, 3): a view of `data`, or, for a compressed
    /// basis, its reconstruction `Σ_j M[k][j] · C_j` (summed in f64, rounded once; approximate
    /// below full rank).
    pub fn term_image(&self, k: usize) -> CowArray<'_, f32, Ix3> {
        let Some(mixing) = &self.mixing else {
            return self.stored_image(k).into();
        };
        let r = mixing.rank;
        let row = &mixing.matrix[k * r..(k + 1) * r];
        let (_, h, w, _) = self.data.dim();
        let data = self.data.as_slice().expect("basis data in standard layout");
        let n = h * w * 3;
        let mut image = Array3::<f32>::zeros((h, w, 3));
        image
            .as_slice_mut()
            .expect("standard layout")
            .par_chunks_mut(4096)
            .enumerate()
            .for_each(|(b, out)| {
                for (i, o) in out.iter_mut().enumerate() {
                    let i = b * 4096 + i;
                    let sum: f64 = (0..r).map(|j| row[j] as f64 * data[j * n + i] as f64).sum();
                    *o = sum as f32;
                }
            });
        image.into()
    }

    /// The basis without its cross terms (`cross1.`, `cross2.`: fluorescence) whose images are
    /// exactly zero: their light never reaches a fluorescent surface that the camera sees, so
    /// dropping them changes no relit pixel. The other terms keep their order and bits. (Not
    /// for a compressed basis, whose images are components: returned as it is.)
    pub fn without_zero_crosses(self) -> BasisSet {
        if self.mixing.is_some() {
            return self;
        }
        let keep: Vec<usize> = (0..self.terms.len())
            .filter(|&k| {
                !matches!(self.terms[k], TermId::Cross { .. })
                    || self.stored_image(k).iter().any(|&v| v != 0.0)
            })
            .collect();
        if keep.len() == self.terms.len() {
            return self;
        }
        let (_, h, w, c) = self.data.dim();
        let n = h * w * c;
        let source = self.data.as_slice().expect("basis data in standard layout");
        let mut values = crate::image::buffer::zeroed(keep.len() * n);
        for (out, &k) in values.chunks_exact_mut(n).zip(&keep) {
            out.copy_from_slice(&source[k * n..(k + 1) * n]);
        }
        BasisSet {
            terms: keep.iter().map(|&k| self.terms[k]).collect(),
            data: Array4::from_shape_vec((keep.len(), h, w, c), values)
                .expect("kept images × height × width × 3"),
            ..self
        }
    }

    /// Stored image `j` of `data` as (height, width, 3): term j, or component j when compressed.
    pub fn stored_image(&self, j: usize) -> ArrayView3<'_, f32> {
        self.data.slice(s![j, .., .., ..])
    }

    /// Compresses the basis to fewer component images (see [`compress()`]).
    pub fn compress(&self, rank: Rank) -> Result<BasisSet> {
        compress(self, rank)
    }

    /// Bytes a relight in `precision` reads: the stored images (4 or 2 bytes per value) and
    /// the wavelet transport's records ([`WaveletTransport::bytes`]).
    pub fn bytes(&self, precision: Precision) -> u64 {
        let value = match precision {
            Precision::F32 => 4,
            Precision::F16 => 2,
        };
        let wavelet = self.wavelet.as_ref().map_or(0, |w| w.bytes(precision));
        (self.data.len() * value + wavelet) as u64
    }

    /// The layer names, in term order.
    pub fn layer_names(&self) -> Vec<String> {
        let names = self.rig.light_names();
        self.terms.iter().map(|t| t.layer_name(&names)).collect()
    }

    /// The scene's own weights, in term order.
    pub fn default_weights(&self) -> Vec<Weight> {
        self.rig.weights(&self.terms)
    }

    /// Writes `Σ_k weights[k] · term_k` into `out` (which must be the basis' size); no allocation.
    /// A compressed basis first maps the K term weights to r component weights
    /// ([`Mixing::component_weights_into`]: f64, rounded to f32 once) and sums the components.
    pub fn relight_into(&self, weights: &[Weight], out: &mut Image) -> Result<()> {
        self.check_relight_sizes(weights, out)?;
        let basis = self
            .data
            .as_slice()
            .ok_or_else(|| Error::Invalid("basis data must be in standard (C) layout".into()))?;
        match &self.mixing {
            None => relight_into(basis, weights, out.as_mut_slice()),
            Some(mixing) => {
                let mut stack = [[0.0f32; 3]; STACK_RANK];
                let mut heap = Vec::new();
                let components = if mixing.rank <= STACK_RANK {
                    &mut stack[..mixing.rank]
                } else {
                    heap.resize(mixing.rank, [0.0; 3]);
                    &mut heap[..]
                };
                mixing.component_weights_into(weights, components);
                relight_into(basis, &*components, out.as_mut_slice());
            }
        }
        Ok(())
    }

    /// Checks that `weights` has one weight per term, `out` the basis' size and, for a
    /// compressed basis, that the mixing fits the data.
    pub fn check_relight_sizes(&self, weights: &[Weight], out: &Image) -> Result<()> {
        if weights.len() != self.terms.len() {
            return Err(Error::Invalid(format!(
                "{} weights given for a basis of {} terms",
                weights.len(),
                self.terms.len()
            )));
        }
        self.check_image_size(out)?;
        if let Some(mixing) = &self.mixing {
            mixing.check(self.terms.len(), self.data.dim().0)?;
        }
        Ok(())
    }

    /// Checks that `out` has the basis' size.
    fn check_image_size(&self, out: &Image) -> Result<()> {
        if (out.width(), out.height()) != (self.meta.width, self.meta.height) {
            return Err(Error::Invalid(format!(
                "output image is {}×{}, the basis {}×{}",
                out.width(),
                out.height(),
                self.meta.width,
                self.meta.height
            )));
        }
        Ok(())
    }

    /// The weights of the stored images (`data`) for K term weights: the term weights themselves
    /// (borrowed), or the r component weights of a compressed basis. With these, any kernel over
    /// `data` relights the basis.
    pub fn image_weights<'w>(&self, weights: &'w [Weight]) -> Cow<'w, [Weight]> {
        match &self.mixing {
            None => Cow::Borrowed(weights),
            Some(mixing) => Cow::Owned(mixing.component_weights(weights)),
        }
    }

    /// The image of `rig`: the weighted sum of the terms plus, with an environment, its direction
    /// term. `out` must be the basis' size.
    pub fn relight_rig_into(&self, rig: &Rig, out: &mut Image) -> Result<()> {
        self.relight_into(&rig.weights(&self.terms), out)?;
        self.add_background(rig, out)
    }

    /// Adds what the environment of `rig` gives besides the weighted terms to `out`: its
    /// direction term and, for a wavelet basis, its wavelet transport (nothing without an
    /// environment, or with it disabled).
    pub fn add_background(&self, rig: &Rig, out: &mut Image) -> Result<()> {
        self.add_direction_term(rig, out)?;
        if let Some(w) = &self.wavelet {
            self.add_wavelet(
                rig,
                Entries::F32(&w.entries),
                &mut CubeLight::default(),
                out,
            )?;
        }
        Ok(())
    }

    /// Adds the wavelet transport of `rig`'s environment to `out`: the light vector computed
    /// into `light` (its buffers are reused), met by every pixel's row, read from `entries`
    /// (the transport's own, or packed by [`WaveletTransport::pack_f16`]). Nothing without a
    /// wavelet transport or an enabled environment.
    pub fn add_wavelet(
        &self,
        rig: &Rig,
        entries: Entries,
        light: &mut CubeLight,
        out: &mut Image,
    ) -> Result<()> {
        self.check_image_size(out)?;
        let (Some(w), Some(env)) = (&self.wavelet, &rig.environment) else {
            return Ok(());
        };
        if !env.enabled {
            return Ok(());
        }
        if env.map.is_none() {
            return Err(Error::Invalid(
                "a wavelet basis relights from an environment map, and the lighting has none"
                    .into(),
            ));
        }
        light.compute(env, w.settings.cube());
        w.add_into(
            entries,
            &light.coefficients,
            self.meta.width as usize,
            out.as_mut_slice(),
        );
        Ok(())
    }

    /// Adds the environment's direction term of `rig` to `out` (nothing without an environment,
    /// or with it disabled).
    pub fn add_direction_term(&self, rig: &Rig, out: &mut Image) -> Result<()> {
        self.check_image_size(out)?;
        if let (Some(background), Some(env)) = (&self.background, &rig.environment) {
            if env.enabled {
                let directions = background.directions.as_slice().ok_or_else(|| {
                    Error::Invalid("background must be in standard layout".into())
                })?;
                let throughput = background.throughput.as_slice().ok_or_else(|| {
                    Error::Invalid("background must be in standard layout".into())
                })?;
                let row = 3 * self.meta.width as usize;
                // With footprints and a map: each pixel's square of directions, averaged.
                let footprint = match (&background.footprint, &env.map) {
                    (Some(f), Some(_)) => Some(f.as_slice().ok_or_else(|| {
                        Error::Invalid("background must be in standard layout".into())
                    })?),
                    _ => None,
                };
                // Rows in parallel; each row's escaping pixels in batches of BATCH, whose map
                // lookups run several at a time (EnvironmentSetting::radiance_many, or
                // radiance_box_many with footprints).
                const BATCH: usize = 64;
                out.as_mut_slice()
                    .par_chunks_mut(row)
                    .zip(directions.par_chunks(row))
                    .zip(throughput.par_chunks(row))
                    .enumerate()
                    .for_each(|(y, ((o, d), t))| {
                        let f = footprint.map(|f| &f[y * row..(y + 1) * row]);
                        let mut pixels = [0usize; BATCH];
                        let mut dirs = [glam::Vec3::ZERO; BATCH];
                        let mut widths = [0.0f32; BATCH];
                        let mut radiance = [glam::Vec3::ZERO; BATCH];
                        let mut add = |count: usize, pixels: &[usize], dirs: &[glam::Vec3]| {
                            match f {
                                None => env.radiance_many(&dirs[..count], &mut radiance[..count]),
                                Some(f) => {
                                    for (w, &p) in widths.iter_mut().zip(&pixels[..count]) {
                                        *w = f[3 * p];
                                    }
                                    env.radiance_box_many(
                                        &dirs[..count],
                                        &widths[..count],
                                        &mut radiance[..count],
                                    );
                                }
                            }
                            for (&p, l) in pixels[..count].iter().zip(&radiance) {
                                for c in 0..3 {
                                    o[3 * p + c] += t[3 * p + c] * l[c];
                                }
                            }
                        };
                        let mut count = 0;
                        for p in 0..t.len() / 3 {
                            if t[3 * p..3 * p + 3] != [0.0; 3] {
                                (pixels[count], dirs[count]) =
                                    (p, glam::Vec3::from_slice(&d[3 * p..]));
                                count += 1;
                                if count == BATCH {
                                    add(count, &pixels, &dirs);
                                    count = 0;
                                }
                            }
                        }
                        add(count, &pixels, &dirs);
                    });
            }
        }
        Ok(())
    }

    /// A new image of `rig` (see [`BasisSet::relight_rig_into`]).
    pub fn relight_rig(&self, rig: &Rig) -> Result<Image> {
        let mut out = Image::new(self.meta.width, self.meta.height);
        self.relight_rig_into(rig, &mut out)?;
        Ok(out)
    }

    /// A new image of `Σ_k weights[k] · term_k`.
    pub fn relight(&self, weights: &[Weight]) -> Result<Image> {
        let mut out = Image::new(self.meta.width, self.meta.height);
        self.relight_into(weights, &mut out)?;
        Ok(out)
    }

    /// Writes the basis as an EXR in the default single-part layout (atomically: a failure
    /// leaves no file).
    pub fn save(&self, path: &Path, precision: Precision) -> Result<()> {
        file::save(self, path, precision, Layout::Single)
    }

    /// Writes the basis as an EXR in `layout` (atomically: a failure leaves no file).
    pub fn save_as(&self, path: &Path, precision: Precision, layout: Layout) -> Result<()> {
        file::save(self, path, precision, layout)
    }

    /// Reads a basis file of either layout, also one written by an earlier release.
    pub fn load(path: &Path) -> Result<BasisSet> {
        file::load(path)
    }
}
