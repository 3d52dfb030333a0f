//! One BVH over every primitive of the scene, shared read-only by all render threads: built by
//! obvhs as a `Bvh2` and collapsed into our four-wide [`Bvh4`] for traversal.
//!
//! Not obvhs' `CwBvh`: obvhs 0.4.0's `CwBvh` misses rays whose direction has a `-0.0`
//! component and its node tests ignore `ray.tmin` (ARCHITECTURE.md, "Decisions"); `tests/geometry.rs`
//! checks that the wrapper handles those rays.

use super::bvh4::Bvh4;
use super::primitive::{Crossing, LocalHit, Placed, Primitive, PrimitiveHit};
use super::{Emitter, EmitterHit, GouraudTriangle, GouraudVertices, Shading, Shape, ShapeGeometry};
use super::{SurfaceHit, TriangleMesh};
use glam::{Vec3, Vec3A};
use obvhs::{ray::Ray, BvhBuildParams};
use rayon::prelude::*;
use std::time::Duration;

/// The most hits [`SceneGeometry::probe`] reports along one segment.
pub const MAX_PROBE_HITS: usize = 8;

/// A shadow ray's unit direction and the length to test ([`SceneGeometry::unoccluded_rays`]).
#[derive(Clone, Copy, Debug)]
pub struct ShadowRay {
    pub direction: Vec3,
    pub distance: f32,
}

/// What [`SceneGeometry::closest_seen`] finds.
pub enum Seen {
    /// No surface: the ray leaves the scene.
    Nothing,
    /// A surface the caller did not ask about.
    Other,
    /// An area light's surface or a surface of a wanted material.
    Surface(SurfaceHit),
}

/// The scene's primitives in BVH order and the BVH over them.
pub struct SceneGeometry {
    primitives: Vec<Placed>,
    bvh: Option<Bvh4>,
    shapes: Vec<Shape>,
    /// The area lights' surfaces, after the shapes (a placed shape id `shapes.len() + k` is
    /// emitter k): light index and shape.
    emitters: Vec<(usize, Emitter)>,
    /// The emitter (index into `emitters`) each shape's surface is, if any (a mesh light
    /// that is a scene shape).
    shape_emitter: Vec<Option<usize>>,
}

impl SceneGeometry {
    /// Builds the BVH. Degenerate (zero-area) triangles are left out: no ray can hit them.
    pub fn build(shapes: &[Shape]) -> Self {
        Self::with_emitters(shapes, &[])
    }

    /// The BVH over `shapes` and the surfaces of the area lights `emitters` (light index,
    /// shape): emitters block light and are seen like any surface, and a hit on one says so
    /// ([`SurfaceHit::emitter`]).
    pub fn with_emitters(shapes: &[Shape], emitters: &[(usize, Emitter)]) -> Self {
        let mut primitives = Vec::new();
        let mut shape_emitter = vec![None; shapes.len()];
        for (k, (_, emitter)) in emitters.iter().enumerate() {
            let shape = (shapes.len() + k) as u32;
            let primitive = match *emitter {
                Emitter::Quad { corner, u, v, .. } => Primitive::parallelogram(corner, u, v),
                Emitter::Disk {
                    center,
                    normal,
                    radius,
                    ..
                } => Primitive::Disk {
                    center,
                    normal,
                    radius,
                },
                Emitter::Sphere { center, radius } => Primitive::Sphere { center, radius },
                Emitter::Mesh(ref mesh) => {
                    match mesh.shape {
                        // Its surface is a shape's, in the BVH already.
                        Some(s) => shape_emitter[s] = Some(k),
                        None => {
                            for (t, &[a, b, c]) in mesh.triangles.iter().enumerate() {
                                let primitive = Primitive::Triangle {
                                    v0: a,
                                    e1: b - a,
                                    e2: c - a,
                                    triangle: t as u32,
                                };
                                primitives.push(Placed { primitive, shape });
                            }
                        }
                    }
                    continue;
                }
            };
            primitives.push(Placed { primitive, shape });
        }
        for (index, shape) in shapes.iter().enumerate() {
            let shape_id = index as u32;
            match &shape.geometry {
                &ShapeGeometry::Sphere { center, radius } => primitives.push(Placed {
                    primitive: Primitive::Sphere { center, radius },
                    shape: shape_id,
                }),
                &ShapeGeometry::Quad { corner, u, v } => primitives.push(Placed {
                    primitive: Primitive::parallelogram(corner, u, v),
                    shape: shape_id,
                }),
                ShapeGeometry::Mesh { mesh, .. } => {
                    for triangle in 0..mesh.triangles.len() {
                        let [a, b, c] = mesh.corners(triangle);
                        let (e1, e2) = (b - a, c - a);
                        if e1.cross(e2).length_squared() > 0.0 {
                            let primitive = Primitive::Triangle {
                                v0: a,
                                e1,
                                e2,
                                triangle: triangle as u32,
                            };
                            primitives.push(Placed {
                                primitive,
                                shape: shape_id,
                            });
                        }
                    }
                }
            }
        }
        let bvh = (!primitives.is_empty()).then(|| {
            let bvh = obvhs::bvh2::builder::build_bvh2(
                &primitives,
                BvhBuildParams {
                    // A four-wide node test costs about one triangle test: smaller leaves than
                    // obvhs' defaults (cost 3, up to 8) pay. Measured on the four-wide tree
                    // (docs/performance.md): the 100k-triangle mesh 0.92 → 0.79 s, the
                    // 80-triangle one 1.04 → 0.97 s.
                    collapse_traversal_cost: 1.0,
                    max_prims_per_leaf: 4,
                    ..BvhBuildParams::medium_build()
                },
                &mut Duration::default(),
            );
            primitives = bvh
                .primitive_indices
                .par_iter()
                .map(|&i| primitives[i as usize])
                .collect();
            Bvh4::collapse(&bvh)
        });
        SceneGeometry {
            primitives,
            bvh,
            shapes: shapes.to_vec(),
            emitters: emitters.to_vec(),
            shape_emitter,
        }
    }

    /// The number of primitives in the BVH.
    pub fn primitive_count(&self) -> usize {
        self.primitives.len()
    }

    /// The closest hit along a ray from `origin` in unit direction `direction`.
    pub fn closest(&self, origin: Vec3, direction: Vec3) -> Option<SurfaceHit> {
        let (placed, crossing) = self.closest_primitive(origin, direction)?;
        let local = placed.primitive.local_hit(origin, direction, crossing);
        Some(self.surface_hit(placed, &local, origin, -direction))
    }

    /// Which primitive each of the first `count` of up to 8 rays from `origin` meets first
    /// (unit `directions`; `None` past `count`), traced together; [`hit_at`](Self::hit_at)
    /// makes one into what [`closest`](Self::closest) gives.
    pub fn first_primitives<const N: usize>(
        &self,
        origin: Vec3,
        directions: &[Vec3; N],
        count: usize,
    ) -> [Option<PrimitiveHit>; N] {
        let Some(bvh) = &self.bvh else {
            return [None; N];
        };
        // A loop, not `map`: in a large caller the compiler can leave map's closure out of line
        // (a call per ray, measured).
        let mut rays = [make_ray(origin, Vec3::X, f32::INFINITY); N];
        for (ray, &d) in rays.iter_mut().zip(directions) {
            *ray = make_ray(origin, d, f32::INFINITY);
        }
        let active = (1u32 << count.min(N)) - 1;
        bvh.closest_packet(&self.primitives, rays, active)
    }

    /// The hit record of a ray's first primitive hit `found` (from
    /// [`first_primitives`](Self::first_primitives) for the same ray): what
    /// [`closest`](Self::closest) gives. (Taking and giving the `Option` lets the record be
    /// written in place, as `closest` writes it: mapped over by the caller, it was built and
    /// then copied, measured.)
    pub fn hit_at(
        &self,
        origin: Vec3,
        direction: Vec3,
        found: Option<PrimitiveHit>,
    ) -> Option<SurfaceHit> {
        let hit = found?;
        let placed = &self.primitives[hit.id as usize];
        let local = placed.primitive.local_hit(origin, direction, hit.crossing);
        Some(self.surface_hit(placed, &local, origin, -direction))
    }

    /// The closest hit as [`closest`](Self::closest) gives it, but worked out only on an area
    /// light's surface or a shape whose material `wanted` (by index) asks for: a ray that only
    /// looks for emitters (a view ray) learns of any other surface that it is there, without
    /// the cost of its hit record.
    pub fn closest_seen(
        &self,
        origin: Vec3,
        direction: Vec3,
        wanted: impl Fn(usize) -> bool,
    ) -> Seen {
        let found = self.closest_primitive(origin, direction);
        self.seen(origin, direction, found, wanted)
    }

    /// What [`closest_seen`](Self::closest_seen) gives for a ray whose first primitive hit
    /// `found` came from [`first_primitives`](Self::first_primitives).
    pub fn seen_at(
        &self,
        origin: Vec3,
        direction: Vec3,
        found: Option<PrimitiveHit>,
        wanted: impl Fn(usize) -> bool,
    ) -> Seen {
        let found = found.map(|f| (&self.primitives[f.id as usize], f.crossing));
        self.seen(origin, direction, found, wanted)
    }

    fn seen(
        &self,
        origin: Vec3,
        direction: Vec3,
        found: Option<(&Placed, Crossing)>,
        wanted: impl Fn(usize) -> bool,
    ) -> Seen {
        let Some((placed, crossing)) = found else {
            return Seen::Nothing;
        };
        let shape = placed.shape as usize;
        // Past the scene's shapes lie the area lights' own surfaces.
        let seen = self
            .shapes
            .get(shape)
            .is_none_or(|s| self.shape_emitter[shape].is_some() || wanted(s.material));
        if !seen {
            return Seen::Other;
        }
        let local = placed.primitive.local_hit(origin, direction, crossing);
        Seen::Surface(self.surface_hit(placed, &local, origin, -direction))
    }

    /// The primitive a ray meets first, and where.
    fn closest_primitive(&self, origin: Vec3, direction: Vec3) -> Option<(&Placed, Crossing)> {
        let ray = make_ray(origin, direction, f32::INFINITY);
        let PrimitiveHit { id, crossing } = self.bvh.as_ref()?.closest(&self.primitives, ray)?;
        Some((&self.primitives[id as usize], crossing))
    }

    /// Calls `each` with every surface of material `material` that the segment from `start`
    /// along unit `direction`, of length `length`, crosses, in order, at most
    /// [`MAX_PROBE_HITS`] of them. Each hit keeps its surface's own orientation (outward for a
    /// sphere; by the winding for triangles and quads), not turned towards the segment:
    /// subsurface scattering needs the side light enters from.
    pub fn probe(
        &self,
        start: Vec3,
        direction: Vec3,
        length: f32,
        material: usize,
        mut each: impl FnMut(SurfaceHit),
    ) {
        let Some(bvh) = &self.bvh else {
            return;
        };
        let (mut origin, mut left) = (start, length);
        let (mut previous, mut reported): (Option<Vec3>, usize) = (None, 0);
        // Other surfaces on the way are stepped over too, within a bound on the work.
        for _ in 0..MAX_PROBE_HITS * 4 {
            let ray = make_ray(origin, direction, left);
            let Some(PrimitiveHit { id, crossing }) = bvh.closest(&self.primitives, ray) else {
                return;
            };
            let placed = &self.primitives[id as usize];
            let local = placed.primitive.local_hit(origin, direction, crossing);
            let step = local.error_scale.max(local.position.abs().max_element()) / 65536.0;
            // The same surface met again from just past it (a grazing segment) is not a second hit.
            let again = previous.is_some_and(|p| p.distance(local.position) <= 4.0 * step);
            let ours = self
                .shapes
                .get(placed.shape as usize)
                .is_some_and(|s| s.material == material);
            if ours && !again {
                each(self.surface_hit(placed, &local, origin, local.normal));
                reported += 1;
                if reported == MAX_PROBE_HITS {
                    return;
                }
            }
            previous = Some(local.position);
            left -= crossing.t + step;
            if left <= 0.0 {
                return;
            }
            origin = local.position + direction * step;
        }
    }

    /// Whether the segment from `origin` along unit `direction` up to `distance` is free.
    pub fn unoccluded(&self, origin: Vec3, direction: Vec3, distance: f32) -> bool {
        self.bvh.as_ref().is_none_or(|bvh| {
            bvh.unoccluded(&self.primitives, make_ray(origin, direction, distance))
        })
    }

    /// Whether each of `rays`, all from `origin`, is unoccluded, as bit i for ray i (at most
    /// 8): [`unoccluded`](Self::unoccluded) for each, the rays walking the tree together
    /// (`Bvh4::unoccluded_packet`) where it is not too deep, one after another where it is.
    /// (Kept out of line: inlined into the shading loop that fills `rays`, the whole took
    /// 1.2× as long with 16 lights, measured.)
    #[inline(never)]
    pub fn unoccluded_rays(&self, origin: Vec3, rays: &[ShadowRay]) -> u32 {
        assert!(rays.len() <= 8, "at most 8 rays at once");
        let all = (1u32 << rays.len()) - 1;
        let Some(bvh) = self.bvh.as_ref().filter(|_| !rays.is_empty()) else {
            return all;
        };
        if !bvh.walks_shadow_packets() {
            return rays.iter().enumerate().fold(0, |visible, (i, ray)| {
                let free = self.unoccluded(origin, ray.direction, ray.distance);
                visible | (u32::from(free) << i)
            });
        }
        // Past the last ray a packet's extra ones (copies of the first) are not traced.
        let ray = |r: &ShadowRay| make_ray(origin, r.direction, r.distance);
        let first = ray(&rays[0]);
        let packet: [Ray; 8] = std::array::from_fn(|i| rays.get(i).map_or(first, ray));
        bvh.unoccluded_packet(&self.primitives, packet, all)
    }

    /// The vertices of the Gouraud-shaded triangle `g` of a hit whose geometric normal is
    /// `geometric_normal`: the same values the hit was shaded with when it was made.
    pub fn gouraud_vertices(&self, g: &GouraudTriangle, geometric_normal: Vec3) -> GouraudVertices {
        let ShapeGeometry::Mesh { mesh, .. } = &self.shapes[g.shape as usize].geometry else {
            unreachable!("only mesh hits are Gouraud-shaded")
        };
        let vertices = mesh.triangles[g.triangle as usize].map(|i| i as usize);
        // The winding normal, exactly: the geometric normal is it times ±1.
        let face = geometric_normal * g.side;
        GouraudVertices {
            positions: vertices.map(|i| mesh.positions[i]),
            normals: vertex_normals(mesh, vertices, face, g.side),
            weights: g.weights,
            viewer: g.viewer,
        }
    }

    fn surface_hit(&self, placed: &Placed, local: &LocalHit, origin: Vec3, wo: Vec3) -> SurfaceHit {
        let side = if local.normal.dot(wo) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let geometric_normal = local.normal * side;
        let Some(shape) = self.shapes.get(placed.shape as usize) else {
            let (light, emitter) = &self.emitters[placed.shape as usize - self.shapes.len()];
            return SurfaceHit {
                position: local.position,
                shadow_position: local.position,
                smooth: false,
                geometric_normal,
                shading_normal: geometric_normal,
                material: 0,
                uv: None,
                error_scale: local.error_scale,
                gouraud: None,
                emitter: Some(EmitterHit {
                    light: *light,
                    emits: emitter.emits(local.normal, wo),
                    reflects: false,
                }),
            };
        };
        let emitter = self.shape_emitter[placed.shape as usize].map(|k| {
            let (light, emitter) = &self.emitters[k];
            EmitterHit {
                light: *light,
                emits: emitter.emits(local.normal, wo),
                reflects: true,
            }
        });
        let mut shading_normal = geometric_normal;
        let mut shadow_position = local.position;
        let mut smooth = false;
        let mut gouraud = None;
        let mut uv = None;
        if let (ShapeGeometry::Mesh { mesh, shading }, Primitive::Triangle { triangle, .. }) =
            (&shape.geometry, placed.primitive)
        {
            let vertices = mesh.triangles[triangle as usize].map(|i| i as usize);
            if !mesh.uvs.is_empty() {
                let [b0, b1, b2] = local.barycentric;
                let [t0, t1, t2] = vertices.map(|i| mesh.uvs[i]);
                uv = Some(t0 * b0 + t1 * b1 + t2 * b2);
            }
            let normals = vertex_normals(mesh, vertices, local.normal, side);
            match shading {
                Shading::Flat => {}
                Shading::Phong => {
                    let [b0, b1, b2] = local.barycentric;
                    shading_normal = (normals[0] * b0 + normals[1] * b1 + normals[2] * b2)
                        .try_normalize()
                        .unwrap_or(geometric_normal);
                    let corners = vertices.map(|i| mesh.positions[i]);
                    smooth = true;
                    shadow_position = terminator_safe_position(
                        local.position,
                        &corners,
                        &normals,
                        local.barycentric,
                    );
                }
                Shading::Gouraud => {
                    gouraud = Some(GouraudTriangle {
                        shape: placed.shape,
                        triangle,
                        side,
                        weights: local.barycentric,
                        viewer: origin,
                    })
                }
            }
            // A normal map bends the flat or interpolated normal, in the front face's frame
            // (Gouraud shading evaluates at the vertices, where a map has no meaning).
            if let (Some(map), Some(uv), Some(corners), None) = (
                &mesh.normal_map,
                uv,
                mesh.tangents.get(triangle as usize),
                gouraud,
            ) {
                let [b0, b1, b2] = local.barycentric;
                let tangent = corners[0] * b0 + corners[1] * b1 + corners[2] * b2;
                shading_normal = map.bend(shading_normal * side, tangent, local.normal, uv) * side;
            }
        }
        SurfaceHit {
            position: local.position,
            shadow_position,
            smooth,
            geometric_normal,
            shading_normal,
            material: shape.material,
            uv,
            error_scale: local.error_scale,
            gouraud,
            emitter,
        }
    }
}

/// The vertex normals of a mesh triangle on the viewer's side (`side` ±1 of the winding normal
/// `face`); a zero (missing) one falls back to the face.
fn vertex_normals(mesh: &TriangleMesh, vertices: [usize; 3], face: Vec3, side: f32) -> [Vec3; 3] {
    vertices.map(|i| {
        let n = mesh.normals[i];
        let n = if n == Vec3::ZERO { face } else { n };
        if n.dot(face) < 0.0 {
            -n * side
        } else {
            n * side
        }
    })
}

/// An obvhs ray (the primitives' tests take one). Adding +0.0 turns a `-0.0` direction
/// component into `+0.0` (obvhs 0.4.0's CwBvh bug; harmless for [`Bvh4`], whose near bound
/// is chosen by the sign of the inverse direction, kept so that `-0.0` never reaches a test).
///
/// The inverse direction is `Ray::new`'s `safe_inverse` per component, bit for bit (tested),
/// in one vector division instead of three scalar ones with branches.
#[inline]
fn make_ray(origin: Vec3, direction: Vec3, tmax: f32) -> Ray {
    let direction = Vec3A::from(direction) + Vec3A::ZERO;
    // safe_inverse: ±1/ε (= ±2²³, exact) where |x| ≤ ε, else 1/x (NaN stays NaN).
    let tiny = direction.abs().cmple(Vec3A::splat(f32::EPSILON));
    let clamped = Vec3A::splat(1.0 / f32::EPSILON).copysign(direction);
    Ray {
        origin: Vec3A::from(origin),
        direction,
        inv_direction: Vec3A::select(tiny, clamped, Vec3A::ONE / direction),
        tmin: 0.0,
        tmax,
    }
}

/// Where shadow rays of a Phong-shaded triangle start (Hanika 2021, "Hacking the Shadow
/// Terminator", Ray Tracing Gems II ch. 4): the hit point lifted onto the curved surface that
/// the vertex normals describe — each vertex's tangent plane, where the point lies below it,
/// blended barycentrically. Without it, coarse meshes show the faceted "shadow terminator" where
/// interpolated normals face a light that the flat triangles themselves block.
fn terminator_safe_position(
    p: Vec3,
    corners: &[Vec3; 3],
    normals: &[Vec3; 3],
    weights: [f32; 3],
) -> Vec3 {
    let mut lifted = p;
    for i in 0..3 {
        let below = (p - corners[i]).dot(normals[i]).min(0.0);
        lifted -= normals[i] * (below * weights[i]);
    }
    lifted
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `closest_seen` finds what `closest` finds and works it out where asked: on an emitter's
    /// surface always, on a shape only if its material is wanted (here material 1 of 0 and 1).
    #[test]
    fn closest_seen_is_closest_where_it_is_wanted() {
        let shape = |material: usize, x: f32| Shape {
            material,
            geometry: ShapeGeometry::Sphere {
                center: Vec3::new(x, 0.0, 0.0),
                radius: 0.4,
            },
        };
        let shapes = [shape(0, -1.0), shape(1, 0.0)];
        let emitters = [(
            0,
            Emitter::Sphere {
                center: Vec3::new(1.0, 0.0, 0.0),
                radius: 0.4,
            },
        )];
        let geometry = SceneGeometry::with_emitters(&shapes, &emitters);
        let mut seen = [0; 4];
        for i in 0..300 {
            let x = -1.6 + 3.2 * (i as f32 + 0.5) / 300.0;
            let (origin, direction) = (Vec3::new(x, 0.1, 3.0), -Vec3::Z);
            let full = geometry.closest(origin, direction);
            match geometry.closest_seen(origin, direction, |m| m == 1) {
                Seen::Nothing => {
                    assert!(full.is_none(), "x = {x}");
                    seen[0] += 1;
                }
                Seen::Other => {
                    let h = full.unwrap();
                    assert!(h.material == 0 && h.emitter.is_none(), "x = {x}");
                    seen[1] += 1;
                }
                Seen::Surface(h) => {
                    let f = full.unwrap();
                    assert_eq!(h.position.to_array(), f.position.to_array());
                    assert_eq!(h.emitter, f.emitter);
                    seen[if h.emitter.is_some() { 3 } else { 2 }] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&n| n > 20), "{seen:?}");
    }

    /// `hit_at` of what `first_primitives` finds is what `closest` gives each ray, and rays
    /// past `count` are not traced.
    #[test]
    fn first_primitives_then_hit_at_is_closest() {
        let shape = |material: usize, center: Vec3| Shape {
            material,
            geometry: ShapeGeometry::Sphere {
                center,
                radius: 0.4,
            },
        };
        let shapes = [
            shape(0, Vec3::new(-0.5, 0.0, 0.0)),
            shape(1, Vec3::new(0.5, 0.2, -0.3)),
            Shape {
                material: 0,
                geometry: ShapeGeometry::Quad {
                    corner: Vec3::new(-2.0, -0.4, 2.0),
                    u: Vec3::new(4.0, 0.0, 0.0),
                    v: Vec3::new(0.0, 0.0, -4.0),
                },
            },
        ];
        let geometry = SceneGeometry::build(&shapes);
        let origin = Vec3::new(0.1, 0.6, 3.0);
        let mut hits = 0;
        for k in 0..200 {
            let count = k % 9;
            let directions: [Vec3; 8] = std::array::from_fn(|i| {
                let (x, y) = (
                    (k % 20) as f32 * 0.1 - 1.0,
                    (k / 20 + i) as f32 * 0.05 - 0.6,
                );
                Vec3::new(x, y, -3.0).normalize()
            });
            let found = geometry.first_primitives(origin, &directions, count);
            for (i, (&d, f)) in directions.iter().zip(found).enumerate() {
                let ours = geometry.hit_at(origin, d, f).map(|h| h.position.to_array());
                let theirs = (i < count)
                    .then(|| geometry.closest(origin, d).map(|h| h.position.to_array()))
                    .flatten();
                assert_eq!(ours, theirs, "batch {k}, ray {i}");
                hits += ours.is_some() as u32;
            }
        }
        assert!(hits > 300, "{hits}");
    }

    #[test]
    fn make_ray_inverts_as_obvhs_does() {
        let values = [
            0.0,
            -0.0,
            f32::EPSILON,
            -f32::EPSILON,
            f32::EPSILON * 1.0000001,
            1e-30,
            -1e-30,
            0.3,
            -0.7,
            1.0,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
        ];
        for &x in &values {
            for &y in &values {
                for &z in &values[..4] {
                    let d = Vec3::new(x, y, z);
                    let ours = make_ray(Vec3::ONE, d, 5.0);
                    let theirs = Ray::new(Vec3A::ONE, Vec3A::from(d) + Vec3A::ZERO, 0.0, 5.0);
                    let (a, b) = (
                        ours.inv_direction.to_array(),
                        theirs.inv_direction.to_array(),
                    );
                    for k in 0..3 {
                        assert!(
                            a[k].to_bits() == b[k].to_bits() || (a[k].is_nan() && b[k].is_nan()),
                            "{d}: {a:?} against {b:?}"
                        );
                    }
                    assert_eq!(
                        ours.direction.to_array().map(f32::to_bits),
                        theirs.direction.to_array().map(f32::to_bits)
                    );
                }
            }
        }
    }
}
