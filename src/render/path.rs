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
//!
//! What the camera sees directly (an emitter or the environment, straight or through mirrors
//! only) can be left to view rays of its own (`[render] view_rays`, [`PathPart`]): an edge
//! between a bright emitter and what stands before it is the noisiest place in an image, and a
//! ray that only looks is a fraction of the cost of one that shades.

use super::estimate::ShadeContext;
use super::subsurface::sample_entry;
use super::{Stream, ENTRY_DEPTH};
use crate::geometry::{offset_origin, PrimitiveHit, Seen, SurfaceHit};
use crate::material::{Brdf, ChannelMap, Frame, Material, Subsurface};
use glam::Vec3;

/// What a path meets, in order.
pub(super) enum PathEvent<'a> {
    /// A surface to shade: each term's radiance towards `wo`, times `throughput`. `depth` counts
    /// the shaded vertices before this one (0: the first surface the camera sees, past mirrors).
    Vertex {
        hit: &'a SurfaceHit,
        /// The model to shade with: the hit's material, or where light enters a translucent
        /// surface, the entry pseudo-surface.
        material: &'a Material,
        wo: Vec3,
        throughput: ChannelMap,
        depth: u32,
    },
    /// The path meets the emitting side of area light `light`, seen by the camera directly or
    /// through mirrors only (after a shaded vertex its light is that vertex's direct term):
    /// the light's unit radiance times `throughput`.
    Emission {
        light: usize,
        throughput: ChannelMap,
    },
    /// The path leaves the scene along `direction` after mirrors (or none). `direct_view`: no
    /// shaded vertex before, so this is what the camera sees of the environment (and
    /// `throughput` is diagonal: only mirrors are on the way).
    Escape {
        direction: Vec3,
        throughput: ChannelMap,
        direct_view: bool,
    },
}

/// Which events a camera ray's path reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum PathPart {
    /// Every event.
    All,
    /// All but what the camera sees directly (`Emission` and `Escape` before the first shaded
    /// vertex): view rays report those.
    Shaded,
    /// Only what the camera sees directly, times `weight` (1/n for n view rays per sample); the
    /// path ends at the first surface it would shade.
    View { weight: f32 },
}

impl PathPart {
    /// Whether the path reports what the camera sees directly: its escape, for a ray that
    /// meets nothing (all such a path reports).
    #[inline]
    pub fn sees_directly(self) -> bool {
        self != PathPart::Shaded
    }
}

/// A camera ray: from `origin` along unit `direction`, reporting as far as `part` asks, with
/// the primitive it meets first if that was found already (`first`: a batch of camera rays is
/// traced together, `SceneGeometry::first_primitives`).
#[derive(Clone, Copy, Debug)]
pub(super) struct CameraRay {
    pub origin: Vec3,
    pub direction: Vec3,
    pub part: PathPart,
    pub first: Option<Option<PrimitiveHit>>,
}

/// Identifies a camera sample's sequences.
#[derive(Clone, Copy)]
pub(super) struct SampleId {
    pub pixel: u32,
    pub index: u32,
}

/// Follows the path of a camera ray and reports what it meets, as far as its part asks.
#[inline]
pub(super) fn trace_path(
    context: &ShadeContext,
    id: SampleId,
    ray: CameraRay,
    mut visit: impl FnMut(PathEvent),
) {
    let (origin, direction, part) = (ray.origin, ray.direction, ray.part);
    let render = &context.scene.render;
    let throughput = match part {
        PathPart::View { weight } => ChannelMap::diagonal(Vec3::splat(weight)),
        PathPart::All | PathPart::Shaded => ChannelMap::IDENTITY,
    };
    let (mut direction, mut throughput) = (direction, throughput);
    // Whether an emitter or escape at this point is reported: seen directly (depth 0) unless
    // view rays report that, or through mirrors since the last shaded vertex.
    let reported = |depth: u32, since_shaded_mirrors: u32| {
        if depth == 0 {
            part.sees_directly()
        } else {
            since_shaded_mirrors > 0
        }
    };
    // A view ray needs the hit only where it can see light: on an emitter or a mirror
    // (`None` ends its path; a textured material is never a mirror, asked about all the same).
    // Other rays take `closest` as it is, so that their hit is written in place.
    // `first`: the ray's first primitive hit, if it was traced already (the camera's ray).
    let view_hit = |origin: Vec3, direction: Vec3, first: Option<Option<PrimitiveHit>>| {
        let mirror = |m: usize| {
            let named = &context.scene.materials[m];
            named.maps.is_some() || named.model.delta_reflectance().is_some()
        };
        let seen = match first {
            Some(found) => context.geometry.seen_at(origin, direction, found, mirror),
            None => context.geometry.closest_seen(origin, direction, mirror),
        };
        match seen {
            Seen::Nothing => Some(None),
            Seen::Other => None,
            Seen::Surface(h) => Some(Some(h)),
        }
    };
    let viewing = matches!(part, PathPart::View { .. });
    let mut hit = if viewing {
        let Some(h) = view_hit(origin, direction, ray.first) else {
            return;
        };
        h
    } else {
        match ray.first {
            Some(found) => context.geometry.hit_at(origin, direction, found),
            None => context.geometry.closest(origin, direction),
        }
    };
    let (mut bounces, mut depth, mut since_shaded_mirrors) = (0u32, 0u32, 0u32);
    loop {
        // Borrowed, not moved out: a hit is large, and only its `Departure` outlives the loop body.
        let Some(h) = hit.as_ref() else {
            if reported(depth, since_shaded_mirrors) {
                visit(PathEvent::Escape {
                    direction,
                    throughput,
                    direct_view: depth == 0,
                });
            }
            return;
        };
        if let Some(emitter) = h.emitter {
            if emitter.emits && reported(depth, since_shaded_mirrors) {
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
        let (weight, next_direction, from) = match material.delta_reflectance() {
            Some(reflectance) => {
                since_shaded_mirrors += 1;
                (
                    ChannelMap::diagonal(reflectance),
                    mirror(direction, h.shading_normal),
                    Departure::of(h),
                )
            }
            // A view ray only looks.
            None if viewing => return,
            None => {
                let wo = -direction;
                let shaded = match material {
                    Material::Subsurface(s) => subsurface_vertex(
                        context,
                        id,
                        h,
                        (material, s),
                        wo,
                        throughput,
                        depth,
                        &mut visit,
                    ),
                    _ => {
                        visit(PathEvent::Vertex {
                            hit: h,
                            material,
                            wo,
                            throughput,
                            depth,
                        });
                        Shaded::Surface
                    }
                };
                if bounces == render.max_bounces {
                    return;
                }
                let next = match shaded {
                    Shaded::Surface => continuation(context, id, h, material, wo, depth)
                        .map(|(weight, direction)| (weight, direction, Departure::of(h))),
                    Shaded::Entry {
                        entry,
                        material,
                        weight,
                    } => continuation(
                        context,
                        id,
                        &entry,
                        &material,
                        entry.shading_normal,
                        depth + ENTRY_DEPTH,
                    )
                    .map(|(w, direction)| {
                        let from = Departure::of(&entry);
                        (ChannelMap::diagonal(weight) * w, direction, from)
                    }),
                    Shaded::Coat { weight } => continuation(context, id, h, material, wo, depth)
                        .map(|(w, direction)| (w.scaled(weight), direction, Departure::of(h))),
                    Shaded::Nothing => None,
                };
                let Some(next) = next else {
                    return;
                };
                (depth, since_shaded_mirrors) = (depth + 1, 0);
                next
            }
        };
        // A direction below the geometric surface (possible where shading normals are
        // interpolated) cannot leave it: the path ends.
        if next_direction.dot(from.geometric_normal) <= 0.0 || weight == ChannelMap::ZERO {
            return;
        }
        throughput = if weight.is_diagonal() {
            throughput.scaled(weight.shifts[0])
        } else {
            throughput * weight
        };
        direction = next_direction;
        let origin = offset_origin(from.position, from.geometric_normal, from.error_scale);
        hit = if viewing {
            let Some(h) = view_hit(origin, direction, None) else {
                return;
            };
            h
        } else {
            context.geometry.closest(origin, direction)
        };
    }
}

/// What the next ray of a path needs of the surface it leaves.
#[derive(Clone, Copy)]
struct Departure {
    position: Vec3,
    geometric_normal: Vec3,
    error_scale: f32,
}

impl Departure {
    #[inline]
    fn of(h: &SurfaceHit) -> Self {
        Departure {
            position: h.position,
            geometric_normal: h.geometric_normal,
            error_scale: h.error_scale,
        }
    }
}

/// How a shaded vertex's path may go on. (Lives on the stack for one vertex: the size of the
/// entry's hit costs nothing, a box would cost an allocation per sample.)
#[allow(clippy::large_enum_variant)]
enum Shaded {
    /// From the surface, by its material's sample.
    Surface,
    /// From where light entered a translucent surface, times `weight` (the subsurface step's).
    Entry {
        entry: SurfaceHit,
        material: Material,
        weight: Vec3,
    },
    /// From a translucent surface's coat, times `weight` (2: the coin that chose it).
    Coat { weight: Vec3 },
    /// Not at all.
    Nothing,
}

/// A translucent surface at `h` (`material`, which is `s`): its coat (if any) shaded as a
/// vertex, then the point where light enters below it (`render/subsurface.rs`) shaded as a
/// vertex of its own, with the subsurface weight in its throughput. The path goes on from one of the two: from inside
/// without a coat, else by a fair coin (`Stream::SubsurfaceBranch`).
#[allow(clippy::too_many_arguments)]
fn subsurface_vertex(
    context: &ShadeContext,
    id: SampleId,
    h: &SurfaceHit,
    (material, s): (&Material, &Subsurface),
    wo: Vec3,
    throughput: ChannelMap,
    depth: u32,
    visit: &mut impl FnMut(PathEvent),
) -> Shaded {
    let coated = s.coat.is_some();
    if coated {
        visit(PathEvent::Vertex {
            hit: h,
            material,
            wo,
            throughput,
            depth,
        });
    }
    let entry = sample_entry(context, id, h, s, wo, depth).map(|e| {
        let material = Material::SubsurfaceEntry(s.entry());
        visit(PathEvent::Vertex {
            hit: &e.hit,
            material: &material,
            wo: e.hit.shading_normal,
            throughput: throughput.scaled(e.weight),
            depth: depth + ENTRY_DEPTH,
        });
        (e, material)
    });
    let inside = !coated
        || context
            .sample(id.pixel, id.index, Stream::SubsurfaceBranch, depth)
            .0
            < 0.5;
    let coin = if coated { 2.0 } else { 1.0 };
    match (inside, entry) {
        (true, Some((e, material))) => Shaded::Entry {
            entry: e.hit,
            material,
            weight: e.weight * coin,
        },
        (true, None) => Shaded::Nothing,
        (false, _) => Shaded::Coat {
            weight: Vec3::splat(coin),
        },
    }
}

/// `direction` reflected about the normal `n` (a perfect mirror).
#[inline]
fn mirror(direction: Vec3, n: Vec3) -> Vec3 {
    (direction - 2.0 * direction.dot(n) * n).normalize_or_zero()
}

/// Where the path goes on from the shaded vertex `h` (its `depth`-th): the material's importance
/// sample, as (`f·cosθ/pdf`, world direction), or `None` where the sample carries nothing. A
/// fluorescent material's weight moves light between channels; every other one is diagonal.
#[inline]
fn continuation(
    context: &ShadeContext,
    id: SampleId,
    h: &SurfaceHit,
    material: &Material,
    wo: Vec3,
    depth: u32,
) -> Option<(ChannelMap, Vec3)> {
    let u = context.sample(id.pixel, id.index, Stream::Continue, depth);
    let frame = Frame::from_normal(h.shading_normal);
    let wo = frame.local_from_world(wo);
    let (wi, weight) = match material {
        Material::Fluorescent(m) => m.sample_map(wo, u)?,
        _ => material
            .sample(wo, u)
            .map(|(wi, w)| (wi, ChannelMap::diagonal(w)))?,
    };
    Some((weight, frame.world_from_local(wi)))
}
