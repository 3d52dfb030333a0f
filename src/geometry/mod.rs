//! Geometry: exact spheres, parallelograms and triangle meshes, the camera, and one obvhs BVH
//! over the whole scene that answers closest-hit and any-hit (shadow) queries.

mod bvh;
mod bvh4;
mod camera;
mod emitter;
pub(crate) mod lanes;
mod mesh;
mod normal_map;
mod obj_faces;
mod primitive;
mod ray_lanes;
pub(crate) mod turns;

pub use bvh::{SceneGeometry, Seen, ShadowRay, MAX_PROBE_HITS};
pub use camera::{Camera, MIN_UP_SINE};
pub use emitter::{EmissiveMesh, Emitter};
pub use mesh::{load_obj, Shading, TriangleMesh};
pub use normal_map::{mikktspace_tangents, NormalMap, MIN_COSINE_TO_SURFACE};
pub use primitive::{Crossing, Primitive, PrimitiveHit};

use glam::Vec3;
use std::sync::Arc;

/// Uniform numbers in [0, 1) from a fixed seed (xorshift64), the same on every run: the random
/// rays, primitives and lights of the lane and traversal tests.
#[cfg(test)]
pub(crate) fn test_numbers() -> impl FnMut() -> f32 {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A shape of the scene with its material (an index into the scene's materials).
#[derive(Clone, Debug)]
pub struct Shape {
    pub material: usize,
    pub geometry: ShapeGeometry,
}

/// What a shape is.
#[derive(Clone, Debug)]
pub enum ShapeGeometry {
    /// An exact sphere (not tessellated).
    Sphere { center: Vec3, radius: f32 },
    /// A parallelogram `corner + a·u + b·v`, a, b ∈ [0, 1]; normal `normalize(u × v)`.
    Quad { corner: Vec3, u: Vec3, v: Vec3 },
    /// A triangle mesh and how its normals are interpolated.
    Mesh {
        mesh: Arc<TriangleMesh>,
        shading: Shading,
    },
}

/// The vertices of the triangle under a Gouraud-shaded hit: the estimator evaluates each term at
/// them and interpolates with `weights` (barycentric), which keeps each term linear in its light.
#[derive(Clone, Copy, Debug)]
pub struct GouraudVertices {
    pub positions: [Vec3; 3],
    /// Unit vertex normals, on the viewer's side of the triangle.
    pub normals: [Vec3; 3],
    pub weights: [f32; 3],
    /// Where the ray came from (the camera, or the previous vertex of a path): each vertex is
    /// shaded as seen from here.
    pub viewer: Vec3,
}

/// The triangle under a Gouraud-shaded hit, by reference: its [`GouraudVertices`] are built
/// where a term is estimated ([`SceneGeometry::gouraud_vertices`]), so that a hit, which a path
/// copies, stays small.
#[derive(Clone, Copy, Debug)]
pub struct GouraudTriangle {
    pub shape: u32,
    pub triangle: u32,
    /// ±1: the side of the triangle's winding normal the viewer is on.
    pub side: f32,
    pub weights: [f32; 3],
    /// Where the ray came from (see [`GouraudVertices::viewer`]).
    pub viewer: Vec3,
}

/// What a camera ray found: the shading point and its frame.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    pub position: Vec3,
    /// Where shadow rays start: `position`, except on Phong-shaded meshes (see
    /// `terminator_safe_position` in `bvh.rs`).
    pub shadow_position: Vec3,
    /// Whether `shading_normal` is interpolated from vertex normals (a Phong-shaded mesh).
    pub smooth: bool,
    /// Unit geometric normal, turned towards the viewer (surfaces are two-sided).
    pub geometric_normal: Vec3,
    /// Unit shading normal, on the same side as `geometric_normal`.
    pub shading_normal: Vec3,
    pub material: usize,
    /// Texture coordinates at the hit (meshes with UVs), barycentrically interpolated.
    pub uv: Option<glam::Vec2>,
    /// Magnitude of the numbers the hit point was computed from: the scale of its rounding error.
    pub error_scale: f32,
    pub gouraud: Option<GouraudTriangle>,
    /// Set where the ray met an area light's surface (which reflects nothing).
    pub emitter: Option<EmitterHit>,
}

/// An area light's surface under a hit: which light, and whether it emits towards the viewer
/// (its front, or either side of a two-sided one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EmitterHit {
    pub light: usize,
    pub emits: bool,
    /// Whether the surface also reflects (a scene shape that emits, as a glTF emissive
    /// material); an emitter of its own reflects nothing.
    pub reflects: bool,
}

/// Where a ray leaving `position` must start so that it cannot hit the surface it leaves:
/// pushed along the geometric normal `normal` (on the side the ray leaves to) by 2⁻¹⁶ of the
/// hit's magnitude, about 500 f32 ulps of it — well above the few ulps of error in a hit point
/// recomputed from the primitive (sphere: reprojected; parallelogram and triangle: from their
/// parameters).
#[inline]
pub fn offset_origin(position: Vec3, normal: Vec3, error_scale: f32) -> Vec3 {
    let scale = error_scale.max(position.abs().max_element());
    position + normal * (scale * (1.0 / 65536.0))
}
