//! The basis: one image per term, with what is needed to relight it ([`Rig`] defaults and the
//! render settings), stored as a multi-layer OpenEXR file (`exr_io.rs`).

mod exr_io;
mod term;

pub use exr_io::Precision;
pub use term::TermId;

use crate::error::{Error, Result};
use crate::image::Image;
use crate::relight::{relight_into, Rig, Weight};
use ndarray::{s, Array3, Array4, ArrayView3};
use rayon::prelude::*;
use std::path::Path;

/// The basis-file format version written to the `relight.version` header attribute.
pub const FORMAT_VERSION: i32 = 1;

/// Settings the basis was rendered with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BasisMeta {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u64,
}

/// A rendered basis: `data[[k, y, x, c]]` is channel c of pixel (x, y) of term `terms[k]`.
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
    pub terms: Vec<TermId>,
    pub data: Array4<f32>,
    /// The exact environment direction term, present when the scene has an environment.
    pub background: Option<Background>,
}

/// The environment direction term: camera rays that escape see the environment itself, at full
/// resolution rather than through SH. Per pixel, `directions` is the mean unit direction of the
/// escaping camera samples and `throughput` their fraction; the relit pixel gains
/// `throughput ⊙ L_env(direction)`, which is linear in the environment.
#[derive(Clone, Debug, PartialEq)]
pub struct Background {
    pub directions: Array3<f32>,
    pub throughput: Array3<f32>,
}

impl BasisSet {
    /// The image of term index `k` as (height, width, 3).
    pub fn term_image(&self, k: usize) -> ArrayView3<'_, f32> {
        self.data.slice(s![k, .., .., ..])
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
    pub fn relight_into(&self, weights: &[Weight], out: &mut Image) -> Result<()> {
        if weights.len() != self.terms.len() {
            return Err(Error::Invalid(format!(
                "{} weights given for a basis of {} terms",
                weights.len(),
                self.terms.len()
            )));
        }
        if (out.width(), out.height()) != (self.meta.width, self.meta.height) {
            return Err(Error::Invalid(format!(
                "output image is {}×{}, the basis {}×{}",
                out.width(),
                out.height(),
                self.meta.width,
                self.meta.height
            )));
        }
        let basis = self
            .data
            .as_slice()
            .ok_or_else(|| Error::Invalid("basis data must be in standard (C) layout".into()))?;
        relight_into(basis, weights, out.as_mut_slice());
        Ok(())
    }

    /// The image of `rig`: the weighted sum of the terms plus, with an environment, its direction
    /// term. `out` must be the basis' size.
    pub fn relight_rig_into(&self, rig: &Rig, out: &mut Image) -> Result<()> {
        self.relight_into(&rig.weights(&self.terms), out)?;
        if let (Some(background), Some(env)) = (&self.background, &rig.environment) {
            if env.enabled {
                let directions = background.directions.as_slice().ok_or_else(|| {
                    Error::Invalid("background must be in standard layout".into())
                })?;
                let throughput = background.throughput.as_slice().ok_or_else(|| {
                    Error::Invalid("background must be in standard layout".into())
                })?;
                // Rows in parallel: each escaping pixel costs a map lookup (two inverse trig calls).
                let row = 3 * self.meta.width as usize;
                out.as_mut_slice()
                    .par_chunks_mut(row)
                    .zip(directions.par_chunks(row))
                    .zip(throughput.par_chunks(row))
                    .for_each(|((o, d), t)| {
                        for ((o, d), t) in o
                            .chunks_exact_mut(3)
                            .zip(d.chunks_exact(3))
                            .zip(t.chunks_exact(3))
                        {
                            if t != [0.0; 3] {
                                let l = env.radiance(glam::Vec3::from_slice(d));
                                for c in 0..3 {
                                    o[c] += t[c] * l[c];
                                }
                            }
                        }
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

    /// Writes the basis as a multi-layer EXR (atomically: a failure leaves no file).
    pub fn save(&self, path: &Path, precision: Precision) -> Result<()> {
        exr_io::save(self, path, precision)
    }

    /// Reads a basis file written by [`BasisSet::save`].
    pub fn load(path: &Path) -> Result<BasisSet> {
        exr_io::load(path)
    }
}
