//! The plan: the terms a scene needs and, for each, the work its estimator does. This is where
//! "model only what the scene requires" lives: a light gets a shadow ray, the ambient term none,
//! and a specular lobe is evaluated only where a material has one.

use crate::basis::TermId;
use crate::geometry::{Shading, ShapeGeometry};
use crate::material::Brdf;
use crate::relight::Rig;
use crate::scene::Scene;
use std::fmt;

/// How a term is estimated at a camera-ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Estimator {
    /// BRDF × cosθ × unit irradiance × visibility by one shadow ray (deterministic per hit).
    DirectLight { light: usize },
    /// The diffuse albedo: unit ambient radiance, no shadows (the notes' `i = aλ`).
    Ambient,
}

/// One term and its estimator.
#[derive(Clone, Debug, PartialEq)]
pub struct TermPlan {
    pub id: TermId,
    pub layer: String,
    pub estimator: Estimator,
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
}

/// The list of terms to render and the features they need.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub terms: Vec<TermPlan>,
    pub features: Features,
}

impl Plan {
    /// One term per light (`light.<name>`) in scene order, then `ambient` if the scene has one.
    pub fn new(scene: &Scene) -> Self {
        let rig = Rig::from_scene(scene);
        let mut ids: Vec<(TermId, Estimator)> = (0..scene.lights.len())
            .map(|i| (TermId::Light(i), Estimator::DirectLight { light: i }))
            .collect();
        if scene.ambient.is_some() {
            ids.push((TermId::Ambient, Estimator::Ambient));
        }
        let terms = ids
            .into_iter()
            .map(|(id, estimator)| TermPlan {
                id,
                layer: id.layer_name(&rig),
                estimator,
            })
            .collect();
        Plan {
            terms,
            features: Features::of(scene),
        }
    }

    pub fn term_ids(&self) -> Vec<TermId> {
        self.terms.iter().map(|t| t.id).collect()
    }
}

impl Features {
    fn of(scene: &Scene) -> Self {
        let mut f = Features::default();
        for shape in &scene.shapes {
            let material = &scene.materials[shape.material].model;
            if !f.materials.contains(&material.type_name()) {
                f.materials.push(material.type_name());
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
        f
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "terms: {}", self.terms.len())?;
        for t in &self.terms {
            let work = match t.estimator {
                Estimator::DirectLight { .. } => {
                    "direct light: BRDF·cosθ·falloff, 1 shadow ray per hit"
                }
                Estimator::Ambient => "ambient: diffuse albedo, no shadow rays",
            };
            writeln!(f, "  {:<24} {work}", t.layer)?;
        }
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
        if !self.features.shading.is_empty() {
            let modes: Vec<_> = self
                .features
                .shading
                .iter()
                .map(|s| format!("{s:?}").to_lowercase())
                .collect();
            writeln!(f, "mesh shading: {}", modes.join(", "))?;
        }
        write!(f, "primitives: {}", self.features.primitives)
    }
}
