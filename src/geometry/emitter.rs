//! The surface of an area light (its sampling is `light/area.rs`): a quad, a disk or a sphere.
//! It lives here because the BVH holds it: an emitter blocks light and is seen.

use glam::Vec3;

/// The shape of an area light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Emitter {
    /// The parallelogram `corner + a·u + b·v`, a, b ∈ [0, 1], facing `normalize(u × v)`.
    Quad {
        corner: Vec3,
        u: Vec3,
        v: Vec3,
        two_sided: bool,
    },
    /// The disk of `radius` about `center`, facing the unit `normal`.
    Disk {
        center: Vec3,
        normal: Vec3,
        radius: f32,
        two_sided: bool,
    },
    /// The sphere of `radius` about `center`, emitting outwards.
    Sphere { center: Vec3, radius: f32 },
}

impl Emitter {
    /// The type name used in scene files.
    pub fn type_name(&self) -> &'static str {
        match self {
            Emitter::Quad { .. } => "quad",
            Emitter::Disk { .. } => "disk",
            Emitter::Sphere { .. } => "sphere",
        }
    }

    /// The emitting area in m².
    pub fn area(&self) -> f32 {
        match *self {
            Emitter::Quad { u, v, .. } => u.cross(v).length(),
            Emitter::Disk { radius, .. } => std::f32::consts::PI * radius * radius,
            Emitter::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
        }
    }

    /// Whether the surface point with unit normal `normal` emits towards unit `towards` (away
    /// from the surface): the front side, or either side of a two-sided quad or disk.
    pub fn emits(&self, normal: Vec3, towards: Vec3) -> bool {
        match *self {
            Emitter::Quad { two_sided, .. } | Emitter::Disk { two_sided, .. } => {
                two_sided || normal.dot(towards) > 0.0
            }
            Emitter::Sphere { .. } => normal.dot(towards) > 0.0,
        }
    }
}
