//! The surface of an area light (its sampling is `light/area.rs`): a quad, a disk, a sphere or
//! a triangle mesh. It lives here because the BVH holds it: an emitter blocks light and is
//! seen.

use glam::Vec3;
use std::sync::Arc;

/// The shape of an area light.
#[derive(Clone, Debug, PartialEq)]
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
    /// Triangles, each facing `(b − a) × (c − a)`.
    Mesh(Arc<EmissiveMesh>),
}

/// An emitting triangle mesh, sampled by area: a triangle with probability proportional to its
/// area, then a uniform point in it.
#[derive(Clone, Debug, PartialEq)]
pub struct EmissiveMesh {
    pub triangles: Vec<[Vec3; 3]>,
    /// The running sum of the triangles' areas, divided by the total.
    cdf: Vec<f32>,
    pub area: f32,
    pub two_sided: bool,
    /// The scene shape whose surface these triangles are (a glTF emissive material: it also
    /// reflects, and is in the BVH as that shape), or `None` for an emitter of its own.
    pub shape: Option<usize>,
}

impl EmissiveMesh {
    /// The mesh of `triangles` (degenerate ones dropped); `None` if none has area.
    pub fn new(triangles: Vec<[Vec3; 3]>, two_sided: bool, shape: Option<usize>) -> Option<Self> {
        let area_of = |t: &[Vec3; 3]| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length() as f64;
        let triangles: Vec<[Vec3; 3]> = triangles
            .into_iter()
            .filter(|t| area_of(t) > 0.0 && t.iter().all(|v| v.is_finite()))
            .collect();
        let total: f64 = triangles.iter().map(area_of).sum();
        if triangles.is_empty() || !(total > 0.0 && total.is_finite()) {
            return None;
        }
        let mut running = 0.0;
        let cdf = triangles
            .iter()
            .map(|t| {
                running += area_of(t);
                (running / total) as f32
            })
            .collect();
        Some(EmissiveMesh {
            triangles,
            cdf,
            area: total as f32,
            two_sided,
            shape,
        })
    }

    /// The triangle that `u` in [0, 1) picks (by area) and `u` rescaled to [0, 1) within its
    /// share, so that the point in it stays stratified.
    pub fn pick(&self, u: f32) -> (usize, f32) {
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.cdf.len() - 1);
        let low = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let width = self.cdf[i] - low;
        let rescaled = if width > 0.0 { (u - low) / width } else { 0.5 };
        (i, rescaled.clamp(0.0, 1.0 - f32::EPSILON / 2.0))
    }
}

impl Emitter {
    /// The type name used in scene files.
    pub fn type_name(&self) -> &'static str {
        match self {
            Emitter::Quad { .. } => "quad",
            Emitter::Disk { .. } => "disk",
            Emitter::Sphere { .. } => "sphere",
            Emitter::Mesh(_) => "mesh",
        }
    }

    /// The emitting area in m².
    pub fn area(&self) -> f32 {
        match *self {
            Emitter::Quad { u, v, .. } => u.cross(v).length(),
            Emitter::Disk { radius, .. } => std::f32::consts::PI * radius * radius,
            Emitter::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
            Emitter::Mesh(ref m) => m.area,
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
            Emitter::Mesh(ref m) => m.two_sided || normal.dot(towards) > 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Triangles of areas 1 and 3: u below 1/4 picks the first, rescaled over its share; a
    /// degenerate triangle is dropped; no area at all is no mesh.
    #[test]
    fn a_mesh_picks_triangles_by_area() {
        let small = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let large = [
            Vec3::ZERO,
            Vec3::new(6.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let flat = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        let mesh = EmissiveMesh::new(vec![small, flat, large], false, None).unwrap();
        assert_eq!((mesh.triangles.len(), mesh.area), (2, 4.0));
        assert_eq!(mesh.pick(0.125), (0, 0.5));
        assert_eq!(mesh.pick(0.625), (1, 0.5));
        assert_eq!(mesh.pick(0.0).0, 0);
        assert!(mesh.pick(0.999_999).1 < 1.0);
        assert!(EmissiveMesh::new(vec![flat], false, None).is_none());
    }
}
