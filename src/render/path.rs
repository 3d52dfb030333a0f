//! Light paths from the camera: where each camera sample's path meets surfaces to shade, up to
//! `[render] max_bounces` reflections, and where it leaves the scene.
//!
//! A path of n reflections (vertices v1 … vn, the light reached from vn) is counted as n
//! bounces; `max_bounces = 1` is direct lighting. At every non-mirror vertex the caller
//! estimates every term there (next-event estimation: the shadow ray of each light, the
//! ambient albedo, the SH transfer), times the path's throughput; then, if bounces remain, the
//! path continues in a direction drawn by the material's own importance sampler (its
//! `f·cosθ/pdf` multiplies the throughput). Perfect mirrors are never shaded: the path reflects
//! on, times the reflectance.
//!
//! The environment is counted once per path: at a shaded vertex by its transfer (which
//! integrates the whole hemisphere, with occlusion), so a continuation that escapes straight
//! from a shaded vertex adds nothing. What escapes after mirrors is reported: after mirrors
//! only (or straight from the camera) it is the direction term; after a shaded vertex and a
//! mirror it is light that vertex's transfer saw as blocked by the mirror.

use super::estimate::ShadeContext;
use super::{stream_sample, Stream};
use crate::geometry::{offset_origin, SurfaceHit};
use crate::material::{Brdf, Frame, Material};
use glam::Vec3;

/// What a path meets, in order.
pub(super) enum PathEvent<'a> {
    /// A surface to shade: each term's radiance towards `wo`, times `throughput`. `depth` counts
    /// the shaded vertices before this one (0: the first surface the camera sees, past mirrors).
    Vertex {
        hit: &'a SurfaceHit,
        wo: Vec3,
        throughput: Vec3,
        depth: u32,
    },
    /// The path meets the emitting side of area light `light`, seen by the camera directly or
    /// through mirrors only (after a shaded vertex its light is that vertex's direct term):
    /// the light's unit radiance times `throughput`.
    Emission { light: usize, throughput: Vec3 },
    /// The path leaves the scene along `direction` after mirrors (or none). `direct_view`: no
    /// shaded vertex before, so this is what the camera sees of the environment.
    Escape {
        direction: Vec3,
        throughput: Vec3,
        direct_view: bool,
    },
}

/// Identifies a camera sample's sequences.
#[derive(Clone, Copy)]
pub(super) struct SampleId {
    pub pixel: u32,
    pub index: u32,
}

/// Follows the path of the camera ray `(origin, direction)` and reports what it meets.
#[inline]
pub(super) fn trace_path(
    context: &ShadeContext,
    id: SampleId,
    origin: Vec3,
    direction: Vec3,
    mut visit: impl FnMut(PathEvent),
) {
    let render = &context.scene.render;
    let (mut direction, mut throughput) = (direction, Vec3::ONE);
    let mut hit = context.geometry.closest(origin, direction);
    let (mut bounces, mut depth, mut since_shaded_mirrors) = (0u32, 0u32, 0u32);
    loop {
        let Some(h) = hit.take() else {
            if depth == 0 || since_shaded_mirrors > 0 {
                visit(PathEvent::Escape {
                    direction,
                    throughput,
                    direct_view: depth == 0,
                });
            }
            return;
        };
        if let Some(emitter) = h.emitter {
            if emitter.emits && (depth == 0 || since_shaded_mirrors > 0) {
                visit(PathEvent::Emission {
                    light: emitter.light,
                    throughput,
                });
            }
            // An emitter of its own reflects nothing: the path ends on it.
            if !emitter.reflects {
                return;
            }
        }
        bounces += 1;
        if bounces > render.max_bounces {
            return;
        }
        let material = &*context.scene.materials[h.material].at(h.uv);
        let next = match material.delta_reflectance() {
            Some(reflectance) => {
                since_shaded_mirrors += 1;
                (reflectance, mirror(direction, h.shading_normal))
            }
            None => {
                let wo = -direction;
                visit(PathEvent::Vertex {
                    hit: &h,
                    wo,
                    throughput,
                    depth,
                });
                if bounces == render.max_bounces {
                    return;
                }
                let Some(next) = continuation(context, id, &h, material, wo, depth) else {
                    return;
                };
                (depth, since_shaded_mirrors) = (depth + 1, 0);
                next
            }
        };
        // A direction below the geometric surface (possible where shading normals are
        // interpolated) cannot leave it: the path ends.
        if next.1.dot(h.geometric_normal) <= 0.0 || next.0 == Vec3::ZERO {
            return;
        }
        throughput *= next.0;
        direction = next.1;
        let origin = offset_origin(h.position, h.geometric_normal, h.error_scale);
        hit = context.geometry.closest(origin, direction);
    }
}

/// `direction` reflected about the normal `n` (a perfect mirror).
#[inline]
fn mirror(direction: Vec3, n: Vec3) -> Vec3 {
    (direction - 2.0 * direction.dot(n) * n).normalize_or_zero()
}

/// Where the path goes on from the shaded vertex `h` (its `depth`-th): the material's importance
/// sample, as (`f·cosθ/pdf`, world direction), or `None` where the sample carries nothing.
#[inline]
fn continuation(
    context: &ShadeContext,
    id: SampleId,
    h: &SurfaceHit,
    material: &Material,
    wo: Vec3,
    depth: u32,
) -> Option<(Vec3, Vec3)> {
    let render = &context.scene.render;
    let u = stream_sample(
        render.sampler,
        render.seed,
        id.pixel,
        id.index,
        Stream::Continue,
        depth,
    );
    let frame = Frame::from_normal(h.shading_normal);
    let (wi, weight) = material.sample(frame.local_from_world(wo), u)?;
    Some((weight, frame.world_from_local(wi)))
}
