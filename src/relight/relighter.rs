//! The sweep API: a [`Relighter`] holds a basis in the precision chosen for relighting (f32,
//! or f16 converted once: half the bytes to read per frame, tiled for up to 32 images) and
//! relights into a caller-owned image for any weights or rig; [`Relighter::sweep`] renders
//! every frame of a [`Sweep`] into one reused buffer.

use crate::basis::{
    relight_into, relight_tiled_into, tile_f16, BasisSet, Entries, Precision, TILED_MAX_TERMS,
};
use crate::error::{Error, Result};
use crate::image::buffer;
use crate::image::Image;
use crate::lighting::{CubeLight, Rig, Sweep, Weight};
use half::f16;
use std::sync::Mutex;

/// A basis ready for repeated relighting.
///
/// ```
/// # let scene = relight::Scene::from_toml(relight::demo::SCENE, "demo", ".")?;
/// # let mut scene = scene; scene.render.width = 16; scene.render.height = 12; scene.render.spp = 1;
/// # let basis = relight::render_basis(&scene, &relight::Plan::new(&scene), &relight::NoProgress)?;
/// use relight::lighting::{Sweep, SweepParameter};
/// use relight::relight::Relighter;
/// let relighter = Relighter::new(&basis, relight::Precision::F16)?;
/// let fade = Sweep { parameter: SweepParameter::LightIntensity { light: "key".into() },
///                    from: glam::Vec3::ZERO, to: glam::Vec3::splat(50.0), frames: 10, endpoint: true };
/// let mut peak = Vec::new();
/// relighter.sweep(&basis.rig, &fade, |_, image| {
///     peak.push(image.as_slice().iter().fold(0f32, |a, &b| a.max(b)));
///     Ok(())
/// })?;
/// assert!(peak[9] > peak[0]);
/// # Ok::<(), relight::Error>(())
/// ```
pub struct Relighter<'a> {
    basis: &'a BasisSet,
    /// The basis images as f16, when relighting from half floats.
    half: Option<HalfImages>,
    /// The wavelet transport's entries packed in f16, when relighting from half floats.
    half_wavelet: Option<Vec<[u16; 4]>>,
    /// The wavelet light vector's buffers, kept from frame to frame.
    light: Mutex<CubeLight>,
}

/// An f16 copy of the basis images, in the layout its relight reads fastest: tiled (every
/// image's values of 16 pixels together, `basis::tile_f16`) up to [`TILED_MAX_TERMS`]
/// images, where that was measured 1.01–1.27× as fast at 1024² (docs/performance.md, "An f16
/// basis in tiles"); planar beyond. The pixels are the same either way.
enum HalfImages {
    Planar(Vec<f16>),
    Tiled(Vec<f16>),
}

impl<'a> Relighter<'a> {
    /// Prepares `basis`; for [`Precision::F16`] converts it (and a wavelet transport's values)
    /// once (an error if a value overflows f16's 65504, never Inf).
    pub fn new(basis: &'a BasisSet, precision: Precision) -> Result<Self> {
        let half_wavelet = match (&basis.wavelet, precision) {
            (Some(w), Precision::F16) => Some(w.pack_f16()?),
            _ => None,
        };
        let half = match precision {
            Precision::F32 => None,
            Precision::F16 => {
                if let Some(v) = basis.data.iter().find(|v| v.abs() > f16::MAX.to_f32()) {
                    return Err(Error::Invalid(format!(
                        "basis value {v} overflows f16 (max 65504): relight in f32"
                    )));
                }
                let (images, height, width, _) = basis.data.dim();
                let n = height * width * 3;
                Some(match basis.data.as_slice() {
                    Some(values) if images <= TILED_MAX_TERMS => {
                        HalfImages::Tiled(tile_f16(values, n, images))
                    }
                    Some(values) => HalfImages::Planar(buffer::from_fn(values.len(), |i| {
                        f16::from_f32(values[i])
                    })),
                    None => {
                        HalfImages::Planar(basis.data.iter().map(|v| f16::from_f32(*v)).collect())
                    }
                })
            }
        };
        Ok(Relighter {
            basis,
            half,
            half_wavelet,
            light: Mutex::new(CubeLight::default()),
        })
    }

    pub fn basis(&self) -> &BasisSet {
        self.basis
    }

    pub fn precision(&self) -> Precision {
        if self.half.is_some() {
            Precision::F16
        } else {
            Precision::F32
        }
    }

    /// `out = Σ_k weights[k] ⊙ term_k` (no direction term); allocation-free.
    pub fn relight_into(&self, weights: &[Weight], out: &mut Image) -> Result<()> {
        match &self.half {
            None => self.basis.relight_into(weights, out),
            Some(half) => {
                self.basis.check_relight_sizes(weights, out)?;
                let images = self.basis.image_weights(weights);
                match half {
                    HalfImages::Planar(values) => relight_into(values, &images, out.as_mut_slice()),
                    HalfImages::Tiled(values) => {
                        relight_tiled_into(values, &images, out.as_mut_slice())
                    }
                }
                Ok(())
            }
        }
    }

    /// The image of `rig`: its weights, plus the environment's direction term and wavelet
    /// transport (the light vector's buffers are reused: no allocation after the first frame).
    pub fn relight_rig_into(&self, rig: &Rig, out: &mut Image) -> Result<()> {
        self.relight_into(&rig.weights(&self.basis.terms), out)?;
        self.basis.add_direction_term(rig, out)?;
        let Some(w) = &self.basis.wavelet else {
            return Ok(());
        };
        let entries = match &self.half_wavelet {
            Some(half) => Entries::F16(half),
            None => Entries::F32(&w.entries),
        };
        let mut light = self.light.lock().unwrap_or_else(|e| e.into_inner());
        self.basis.add_wavelet(rig, entries, &mut light, out)
    }

    /// Renders every frame of `sweep` (starting from `base`) into one buffer and hands it to
    /// `frame(index, image)`; frames are computed one at a time, when needed.
    pub fn sweep(
        &self,
        base: &Rig,
        sweep: &Sweep,
        mut frame: impl FnMut(usize, &Image) -> Result<()>,
    ) -> Result<()> {
        let mut image = Image::new(self.basis.meta.width, self.basis.meta.height);
        for (i, rig) in sweep.rigs(base).enumerate() {
            self.relight_rig_into(&rig?, &mut image)?;
            frame(i, &image)?;
        }
        Ok(())
    }
}
