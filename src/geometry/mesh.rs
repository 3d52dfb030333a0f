//! Triangle meshes from Wavefront OBJ files (through `tobj`), with or without normals.

use super::normal_map::NormalMap;
use glam::{Vec2, Vec3, Vec4};
use std::path::Path;

/// How normals are interpolated within a triangle (the notes' "shading within polygons").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shading {
    /// One normal per triangle: the geometric one.
    Flat,
    /// Every term evaluated at the three vertices and interpolated (linear in each light).
    Gouraud,
    /// The vertex normals interpolated, the terms evaluated with that normal at the hit.
    Phong,
}

impl Shading {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "flat" => Some(Shading::Flat),
            "gouraud" => Some(Shading::Gouraud),
            "phong" => Some(Shading::Phong),
            _ => None,
        }
    }
}

/// An indexed triangle mesh. `normals` has one entry per position; an entry may be zero where
/// the file's normal was zero-length, in which case shading falls back to the face normal.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates, one per position, or empty (glTF's `TEXCOORD_0`).
    pub uvs: Vec<Vec2>,
    /// A normal map (glTF's `normalTexture`), read at `uvs` in the frame of `tangents`.
    pub normal_map: Option<NormalMap>,
    /// Each triangle's corner tangents `[T, w]` (see `normal_map.rs`), or empty (no normal map).
    pub tangents: Vec<[Vec4; 3]>,
}

impl TriangleMesh {
    /// Builds a mesh; without `normals`, computes area-weighted vertex normals.
    pub fn new(positions: Vec<Vec3>, normals: Option<Vec<Vec3>>, triangles: Vec<[u32; 3]>) -> Self {
        let mut mesh = TriangleMesh {
            normals: normals.unwrap_or_default(),
            positions,
            triangles,
            ..TriangleMesh::default()
        };
        if mesh.normals.len() != mesh.positions.len() {
            mesh.normals = mesh.area_weighted_normals();
        }
        for n in &mut mesh.normals {
            *n = unit_or_zero(*n);
        }
        mesh
    }

    fn area_weighted_normals(&self) -> Vec<Vec3> {
        let mut normals = vec![Vec3::ZERO; self.positions.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let face = (b - a).cross(c - a); // length = 2 × area: area weighting
            for &i in t {
                normals[i as usize] += face;
            }
        }
        normals
    }

    /// The corners of triangle `index`.
    pub fn corners(&self, index: usize) -> [Vec3; 3] {
        self.triangles[index].map(|i| self.positions[i as usize])
    }
}

/// `n` normalised, or zero for a zero or non-finite `n`. Where `|n|²` leaves f32's normal range
/// (a file normal of 1e-20 or 1e30) `n` is first divided by its largest component: its direction
/// is well defined even though its squared length under- or overflows.
fn unit_or_zero(n: Vec3) -> Vec3 {
    if n.length_squared().is_normal() {
        return n.try_normalize().unwrap_or(Vec3::ZERO);
    }
    let largest = n.abs().max_element();
    if largest > 0.0 && largest.is_finite() {
        (n / largest).try_normalize().unwrap_or(Vec3::ZERO)
    } else {
        Vec3::ZERO
    }
}

/// Loads every mesh of an OBJ file into one triangle mesh (polygons are triangulated).
/// The error is a one-line reason; the caller adds the file and key.
pub fn load_obj(path: &Path) -> Result<TriangleMesh, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let bytes =
        crate::io::read_input(path, "mesh", crate::io::BINARY_CAP).map_err(|e| e.to_string())?;
    super::obj_faces::check_faces(&bytes).map_err(|m| format!("mesh '{}': {m}", path.display()))?;
    // Materials come from the scene, not from the OBJ's .mtl: none are loaded.
    let (models, _materials) = tobj::load_obj_buf(&mut bytes.as_slice(), &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .map_err(|e| format!("cannot load mesh '{}': {e}", path.display()))?;
    let merged = merge_models(&models)
        .ok_or_else(|| format!("mesh '{}' has a face index out of range", path.display()))?;
    let (positions, normals, triangles, all_have_normals) = merged;
    if triangles.is_empty() {
        return Err(format!("mesh '{}' has no faces", path.display()));
    }
    let area = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        (b - a).cross(c - a).length_squared()
    };
    if !triangles.iter().any(|t| area(t) > 0.0) {
        return Err(format!(
            "every face of mesh '{}' is degenerate (zero area): nothing to render",
            path.display()
        ));
    }
    if let Some(p) = positions.iter().find(|p| !p.is_finite()) {
        return Err(format!(
            "mesh '{}' has a non-finite vertex {p}",
            path.display()
        ));
    }
    if let Some(n) = normals.iter().find(|n| !n.is_finite()) {
        return Err(format!(
            "mesh '{}' has a non-finite normal {n}",
            path.display()
        ));
    }
    Ok(TriangleMesh::new(
        positions,
        all_have_normals.then_some(normals),
        triangles,
    ))
}

/// Every model's vertices, normals (zero where a model has none) and triangles in one list,
/// and whether every model had normals; `None` when a face indexes past its model's vertices.
#[allow(clippy::type_complexity)]
fn merge_models(models: &[tobj::Model]) -> Option<(Vec<Vec3>, Vec<Vec3>, Vec<[u32; 3]>, bool)> {
    let (mut positions, mut normals, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
    let mut all_have_normals = true;
    for model in models {
        let m = &model.mesh;
        let base = positions.len() as u32;
        let vertex_count = m.positions.len() / 3;
        positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if m.normals.len() == m.positions.len() {
            normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2])),
            );
        } else {
            all_have_normals = false;
            normals.extend(std::iter::repeat_n(Vec3::ZERO, vertex_count));
        }
        for t in m.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize >= vertex_count) {
                return None;
            }
            triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
    }
    Some((positions, normals, triangles, all_have_normals))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computed_normals_are_area_weighted_and_unit() {
        // Two triangles of a unit square in the z = 0 plane, wound counter-clockwise: +z.
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let mesh = TriangleMesh::new(positions, None, vec![[0, 1, 2], [0, 2, 3]]);
        for n in &mesh.normals {
            assert!((*n - Vec3::Z).length() < 1e-6, "{n}");
        }
    }

    #[test]
    fn tiny_and_huge_file_normals_keep_their_direction() {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let s = std::f32::consts::FRAC_1_SQRT_2;
        for scale in [1e-30f32, 1e-20, 1e30, f32::MAX] {
            let n = Vec3::new(scale, scale, 0.0);
            let mesh = TriangleMesh::new(positions.clone(), Some(vec![n; 3]), vec![[0, 1, 2]]);
            // (1, 1, 0)/√2 to a couple of roundings (the division by √2's length).
            assert!(
                (mesh.normals[0] - Vec3::new(s, s, 0.0)).length() < 1e-6,
                "{scale}"
            );
        }
    }

    #[test]
    fn zero_length_file_normals_become_zero_for_fallback() {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let mesh = TriangleMesh::new(
            positions,
            Some(vec![Vec3::ZERO, Vec3::Z * 2.0, Vec3::Z]),
            vec![[0, 1, 2]],
        );
        assert_eq!(mesh.normals[0], Vec3::ZERO);
        assert_eq!(mesh.normals[1], Vec3::Z);
    }
}
