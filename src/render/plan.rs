//! The plan: the terms a scene needs and, for each, the work its estimator does. This is where
//! "model only what the scene requires" lives: a light gets a shadow ray, the ambient term none,
//! SH terms exist only with an environment (and take the closed form where the scene allows),
//! and a specular lobe is evaluated only where a material has one.

use crate::environment::WaveletSettings;
use crate::geometry::{Shading, ShapeGeometry};
use crate::lighting::TermId;
use crate::material::Brdf;
use crate::scene::Scene;
use std::fmt;

/// How a term is estimated at a camera-ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Estimator {
    /// BRDF × cosθ × unit irradiance × visibility by one shadow ray (deterministic per hit).
    DirectLight { light: usize },
    /// The diffuse albedo: unit ambient radiance, no shadows (the notes' `i = aλ`).
    Ambient,
    /// SH band `index` of the environment transfer; all bands are estimated together.
    Sh { index: usize },
}

/// One term and its estimator.
#[derive(Clone, Debug, PartialEq)]
pub struct TermPlan {
    pub id: TermId,
    pub layer: String,
    pub estimator: Estimator,
}

/// How the SH transfer of a material is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransferPath {
    /// Lambertian without occlusion: `albedo/π · A_l · Y_lm(n)` (Ramamoorthi–Hanrahan), no samples.
    ClosedForm,
    /// Directions drawn by BRDF importance sampling, one per pixel sample, all bands at once.
    Sampled,
}

/// The environment part of the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentPlan {
    pub order: u32,
    /// Why this order (for `sh_order = "auto"`, the rule that chose it).
    pub order_reason: String,
    pub shadows: bool,
    /// The transfer path per material index.
    pub paths: Vec<TransferPath>,
    /// With `Some`, the transport is rendered in the wavelet basis on this cube (and there are
    /// no SH terms); `basis_reason` says why.
    pub wavelet: Option<WaveletSettings>,
    pub basis_reason: String,
}

/// What the scene's materials and shapes need.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Features {
    /// Material type names present, in first-use order.
    pub materials: Vec<&'static str>,
    /// Whether any used material has a specular (view-dependent) lobe.
    pub specular: bool,
    /// Mesh shading modes present.
    pub shading: Vec<Shading>,
    pub primitives: usize,
    /// The lights that are area lights (by index): sampled, and seen by the camera.
    pub area_lights: Vec<usize>,
    /// Whether the ambient term is seen through the geometry (`[ambient] occlusion`).
    pub ambient_occlusion: bool,
    /// The translucent materials that shapes use: name, their diffusion length 1/σtr per
    /// channel in scene units (`f32::INFINITY` without absorption), their probe radius.
    pub subsurface: Vec<(String, [f32; 3], f32)>,
    /// The fluorescent materials that shapes use and that move light between channels.
    pub fluorescent: Vec<String>,
}

/// The list of terms to render and the features they need.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub terms: Vec<TermPlan>,
    pub environment: Option<EnvironmentPlan>,
    pub features: Features,
    /// `[render] max_bounces`: 1 is direct lighting; more continues paths (see `render/path.rs`).
    pub max_bounces: u32,
    /// 3 where a fluorescent surface moves light between channels (every term of a light of
    /// its own is followed by its `cross1.` and `cross2.` terms, in two blocks after them),
    /// else 1.
    pub shifts: usize,
}

impl Plan {
    /// One term per light (`light.<name>`) in scene order, then `ambient` if the scene has one,
    /// then `sh.<l>.<m>` for l ≤ the SH order if it has an environment.
    pub fn new(scene: &Scene) -> Self {
        let names: Vec<&str> = scene.lights.iter().map(|l| l.name.as_str()).collect();
        let mut ids: Vec<(TermId, Estimator)> = (0..scene.lights.len())
            .map(|i| (TermId::Light(i), Estimator::DirectLight { light: i }))
            .collect();
        if scene.ambient.is_some() {
            ids.push((TermId::Ambient, Estimator::Ambient));
        }
        let environment = scene.environment.as_ref().map(|env| {
            let (wavelet, basis_reason) = scene.environment_basis();
            // At most every sample of a pixel estimates the transport.
            let wavelet = wavelet.map(|w| crate::environment::WaveletSettings {
                samples: w.samples.min(scene.render.spp),
                ..w
            });
            let (order, order_reason) = match wavelet {
                Some(_) => (0, "no SH terms: the wavelet basis".to_string()),
                None => scene.sh_order(),
            };
            let paths = scene
                .materials
                .iter()
                .map(|m| {
                    if m.model.closed_form_sh_transfer() && !env.shadows {
                        TransferPath::ClosedForm
                    } else {
                        TransferPath::Sampled
                    }
                })
                .collect();
            EnvironmentPlan {
                order,
                order_reason,
                shadows: env.shadows,
                paths,
                wavelet,
                basis_reason,
            }
        });
        if let Some(env) = environment.as_ref().filter(|e| e.wavelet.is_none()) {
            for l in 0..=env.order {
                for m in -(l as i32)..=l as i32 {
                    let id = TermId::Sh { l, m };
                    ids.push((
                        id,
                        Estimator::Sh {
                            index: id.sh_index().expect("an SH term"),
                        },
                    ));
                }
            }
        }
        let features = Features::of(scene);
        let shifts = if features.fluorescent.is_empty() {
            1
        } else {
            3
        };
        let crosses: Vec<(TermId, Estimator)> = (1..shifts as u8)
            .flat_map(|shift| {
                ids.iter().map(move |&(id, estimator)| {
                    let of = id.source().expect("a term of its own light");
                    (TermId::Cross { of, shift }, estimator)
                })
            })
            .collect();
        let terms = ids
            .into_iter()
            .chain(crosses)
            .map(|(id, estimator)| TermPlan {
                id,
                layer: id.layer_name(&names),
                estimator,
            })
            .collect();
        Plan {
            terms,
            environment,
            features,
            max_bounces: scene.render.max_bounces,
            shifts,
        }
    }

    /// The number of terms of a light of their own (before any cross terms).
    pub fn source_terms(&self) -> usize {
        self.terms.len() / self.shifts
    }

    pub fn term_ids(&self) -> Vec<TermId> {
        self.terms.iter().map(|t| t.id).collect()
    }

    /// The range of term indices holding the SH terms of their own (empty without an
    /// environment; their cross terms, with fluorescence, come after every source term).
    pub fn sh_terms(&self) -> std::ops::Range<usize> {
        let n = self.source_terms();
        let start = self.terms[..n]
            .iter()
            .position(|t| matches!(t.estimator, Estimator::Sh { .. }))
            .unwrap_or(n);
        start..n
    }
}

impl Features {
    fn of(scene: &Scene) -> Self {
        let mut f = Features::default();
        for shape in &scene.shapes {
            let named = &scene.materials[shape.material];
            let material = &named.model;
            if !f.materials.contains(&material.type_name()) {
                f.materials.push(material.type_name());
            }
            if let crate::material::Material::Subsurface(s) = material {
                if !f.subsurface.iter().any(|(n, ..)| *n == named.name) {
                    let length = s.diffusion_length();
                    f.subsurface.push((named.name.clone(), length, s.r_max()));
                }
            }
            if let crate::material::Material::Fluorescent(m) = material {
                if m.crosses() && !f.fluorescent.contains(&named.name) {
                    f.fluorescent.push(named.name.clone());
                }
            }
            f.specular |= material.has_specular();
            match &shape.geometry {
                ShapeGeometry::Mesh { mesh, shading } => {
                    if !f.shading.contains(shading) {
                        f.shading.push(*shading);
                    }
                    f.primitives += mesh.triangles.len();
                }
                _ => f.primitives += 1,
            }
        }
        f.ambient_occlusion = scene.ambient.is_some_and(|a| a.occlusion.is_some());
        f.area_lights = (0..scene.lights.len())
            .filter(|&i| matches!(scene.lights[i].kind, crate::light::LightKind::Area(_)))
            .collect();
        f
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_terms(f)?;
        self.fmt_materials(f)?;
        self.fmt_paths(f)?;
        write!(f, "primitives: {}", self.features.primitives)
    }
}

impl Plan {
    /// The term count, a line per light or ambient term and one for all SH terms.
    fn fmt_terms(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "terms: {}", self.terms.len())?;
        for t in self.terms[..self.source_terms()]
            .iter()
            .filter(|t| !matches!(t.estimator, Estimator::Sh { .. }))
        {
            let work = match t.estimator {
                Estimator::DirectLight { light } if self.features.area_lights.contains(&light) => {
                    "area light: 1 point on the emitter and 1 shadow ray per sample; seen directly and in mirrors"
                }
                Estimator::DirectLight { .. } => {
                    "direct light: BRDF·cosθ·falloff, 1 shadow ray per hit"
                }
                Estimator::Ambient if self.features.ambient_occlusion => {
                    "ambient occlusion: albedo × the unoccluded share, 1 cosine-weighted ray per sample"
                }
                _ => "ambient: diffuse albedo, no shadow rays",
            };
            writeln!(f, "  {:<24} {work}", t.layer)?;
        }
        if let Some(w) = self.environment.as_ref().and_then(|e| e.wavelet) {
            self.fmt_wavelet(f, &w)?;
        } else if let Some(env) = &self.environment {
            let n = self.sh_terms().len();
            writeln!(
                f,
                "  sh.0.0 … sh.{0}.{0} ({n} terms) environment transfer, order {0} ({1})",
                env.order, env.order_reason
            )?;
            let occlusion = if env.shadows {
                "with occlusion (1 shadow ray per sample)"
            } else {
                "no occlusion"
            };
            writeln!(
                f,
                "    {occlusion}; camera rays that escape: exact direction term"
            )?;
        }
        if self.shifts > 1 {
            writeln!(
                f,
                "  cross1.* cross2.* ({} terms) fluorescence ({}) moves light between channels: each term above gets two cross-channel terms, estimated with it at fluorescent surfaces; a cross term its light never brings to a fluorescent surface is exactly zero and is dropped after the render (`relight info BASIS` lists the ones kept)",
                self.terms.len() - self.source_terms(),
                self.features.fluorescent.join(", ")
            )?;
        }
        Ok(())
    }

    /// The wavelet transport: its cube, cut, work per sample and memory bound.
    fn fmt_wavelet(&self, f: &mut fmt::Formatter<'_>, w: &WaveletSettings) -> fmt::Result {
        let env = self
            .environment
            .as_ref()
            .expect("a wavelet plan has an environment");
        let n = w.size;
        writeln!(
            f,
            "  environment: wavelet transport on a 6×{n}×{n} cube map ({} texels, non-standard 2D Haar per face) ({})",
            6 * n * n,
            env.basis_reason
        )?;
        let occlusion = if env.shadows {
            "1 shadow ray per texel above the surface"
        } else {
            "no occlusion"
        };
        writeln!(
            f,
            "    the first {} sample(s) per pixel, per shaded vertex: one point in every texel, {occlusion}; per pixel the largest Haar coefficients until at most {}² of the row's energy is left out, at most {}",
            w.samples, w.threshold, w.kept
        )?;
        writeln!(f, "    camera rays that escape: exact direction term")
    }

    /// The materials and their lobes, how the SH transfer is computed, the mesh shading modes.
    fn fmt_materials(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lobes = if self.features.specular {
            "diffuse + specular"
        } else {
            "diffuse only (no specular work)"
        };
        writeln!(
            f,
            "materials: {} ({lobes})",
            self.features.materials.join(", ")
        )?;
        if let Some(env) = self.environment.as_ref().filter(|e| e.wavelet.is_none()) {
            let closed = env
                .paths
                .iter()
                .filter(|p| **p == TransferPath::ClosedForm)
                .count();
            writeln!(
                f,
                "SH transfer: {closed} material(s) in closed form A_l, {} sampled",
                env.paths.len() - closed
            )?;
        }
        for (name, length, r_max) in &self.features.subsurface {
            let l = length.map(|l| format!("{l:.3}"));
            writeln!(
                f,
                "subsurface: {name}: dipole, diffusion length 1/σtr = {} / {} / {} units (RGB), probe radius {r_max:.3}; per sample 1 probe and every term at the entry point",
                l[0], l[1], l[2]
            )?;
        }
        if !self.features.shading.is_empty() {
            let modes: Vec<_> = self
                .features
                .shading
                .iter()
                .map(|s| format!("{s:?}").to_lowercase())
                .collect();
            writeln!(f, "mesh shading: {}", modes.join(", "))?;
        }
        Ok(())
    }

    /// How paths go on: direct lighting only, or up to `max_bounces` bounces.
    fn fmt_paths(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.max_bounces {
            1 => writeln!(f, "paths: direct lighting only (max_bounces = 1); mirrors show the environment"),
            n => writeln!(
                f,
                "paths: up to {n} bounces; each shaded vertex adds every term, then the path continues by the material's importance sampling; mirrors reflect paths on"
            ),
        }
    }
}
