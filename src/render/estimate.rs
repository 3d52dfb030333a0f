//! The per-term estimators, shared by the basis renderer and `direct`: given a camera-ray hit,
//! the radiance towards the camera of one term at unit intensity. One path serves every light
//! type through [`LightKind::incident`](crate::light::LightKind::incident).

use super::Estimator;
use crate::geometry::{offset_origin, SceneGeometry, SurfaceHit};
use crate::light::LightKind;
use crate::material::{Brdf, Frame, Material};
use crate::scene::Scene;
use glam::Vec3;

/// What the estimators read: the scene and its BVH.
pub struct ShadeContext<'a> {
    pub scene: &'a Scene,
    pub geometry: &'a SceneGeometry,
}

/// A shading point: where, with which normals, seen from where.
struct ShadingPoint {
    position: Vec3,
    /// Where the shadow ray starts (before the offset against self-intersection).
    shadow_position: Vec3,
    /// Whether the shading normal is interpolated (Phong-shaded mesh).
    smooth: bool,
    geometric_normal: Vec3,
    shading_normal: Vec3,
    wo: Vec3,
    error_scale: f32,
}

impl ShadeContext<'_> {
    /// The radiance of one term at a hit, seen along `wo` (unit, towards the camera).
    #[inline]
    pub fn estimate(&self, estimator: Estimator, hit: &SurfaceHit, wo: Vec3) -> Vec3 {
        let material = &self.scene.materials[hit.material].model;
        match estimator {
            Estimator::Ambient => material.ambient_albedo(),
            Estimator::DirectLight { light } => {
                let kind = &self.scene.lights[light].kind;
                match &hit.gouraud {
                    None => {
                        let point = ShadingPoint {
                            position: hit.position,
                            shadow_position: hit.shadow_position,
                            smooth: hit.smooth,
                            geometric_normal: hit.geometric_normal,
                            shading_normal: hit.shading_normal,
                            wo,
                            error_scale: hit.error_scale,
                        };
                        self.direct_light(kind, material, &point)
                    }
                    // Gouraud: the term evaluated at each vertex (with its own shadow ray), then
                    // interpolated: a fixed linear combination, so still linear in the light.
                    Some(g) => (0..3)
                        .map(|i| {
                            let point = ShadingPoint {
                                position: g.positions[i],
                                shadow_position: g.positions[i],
                                smooth: false,
                                geometric_normal: g.normals[i],
                                shading_normal: g.normals[i],
                                wo: (self.scene.camera.position - g.positions[i])
                                    .normalize_or_zero(),
                                error_scale: hit.error_scale,
                            };
                            self.direct_light(kind, material, &point) * g.weights[i]
                        })
                        .fold(Vec3::ZERO, |a, b| a + b),
                }
            }
        }
    }

    /// `f(wo, wi) · cosθi · E(d) · V` for a light at unit intensity.
    #[inline]
    fn direct_light(&self, kind: &LightKind, material: &Material, point: &ShadingPoint) -> Vec3 {
        let Some(incident) = kind.incident(point.position) else {
            return Vec3::ZERO;
        };
        // Light from behind the geometric surface cannot arrive, whatever the shading normal says;
        // except on smooth (Phong-shaded) meshes, where the shadow ray from the lifted point
        // decides, so that the terminator follows the smooth surface rather than the facets.
        if !point.smooth && incident.wi.dot(point.geometric_normal) <= 0.0 {
            return Vec3::ZERO;
        }
        let cos_theta = incident.wi.dot(point.shading_normal);
        if cos_theta <= 0.0 {
            return Vec3::ZERO;
        }
        let frame = Frame::from_normal(point.shading_normal);
        let f = material.eval(
            frame.local_from_world(point.wo),
            frame.local_from_world(incident.wi),
        );
        if f == Vec3::ZERO {
            return Vec3::ZERO;
        }
        let origin = offset_origin(
            point.shadow_position,
            point.geometric_normal,
            point.error_scale,
        );
        let visible = match *kind {
            LightKind::Point { position, .. } => {
                let to_light = position - origin;
                let distance = to_light.length();
                distance > 0.0
                    && self
                        .geometry
                        .unoccluded(origin, to_light / distance, distance)
            }
            LightKind::Directional { .. } => {
                self.geometry.unoccluded(origin, incident.wi, f32::INFINITY)
            }
        };
        if !visible {
            return Vec3::ZERO;
        }
        f * (cos_theta * incident.irradiance)
    }
}
