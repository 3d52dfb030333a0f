//! Tangent-space normal maps (glTF's `normalTexture`): the shading normal at a hit bent by a
//! texel, in the frame of the interpolated normal `N`, tangent `T` and bitangent
//! `B = w·(N × T)` (glTF 2.0 §3.7.2.1):
//!
//! `n = normalize(x·T + y·B + z·N)`, `(x, y, z) = (2·texel − 1)·(scale, scale, 1)`.
//!
//! Tangents come per triangle corner, from the file's `TANGENT` or made by MikkTSpace (the
//! `bevy_mikktspace` crate, byte-identical to the reference C code) with the v axis flipped:
//! glTF's v runs down the image, MikkTSpace's (and the maps', "green up") up. A normal map is
//! part of the surface, like its vertex normals, so it lives with the mesh and the basis stays
//! linear.

use crate::image::texture::Texture;
use glam::{Vec2, Vec3, Vec4};
use std::sync::Arc;

/// The smallest cosine a bent normal keeps with the geometric normal: a map that tilts it to or
/// past the surface's horizon is lifted back to about 0.6° above it, so that it stays on the
/// viewer's side (what every shading frame assumes).
pub const MIN_COSINE_TO_SURFACE: f32 = 0.01;

/// A mesh's normal map: the texture (linear, as stored) and glTF's `scale`, which multiplies
/// the texel's x and y.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalMap {
    pub texture: Arc<Texture>,
    pub scale: f32,
}

impl NormalMap {
    /// The bent unit normal at `uv`, in the frame of the front face's unit shading normal `n`
    /// and the interpolated tangent `tangent` (xyz: direction, w: the bitangent's sign);
    /// `geometric` is the front face's unit geometric normal. `n` itself where the frame is
    /// degenerate (a tangent along the normal) or the texel is not a direction.
    pub fn bend(&self, n: Vec3, tangent: Vec4, geometric: Vec3, uv: Vec2) -> Vec3 {
        let t = tangent.truncate();
        let Some(t) = (t - n * n.dot(t)).try_normalize() else {
            return n;
        };
        let b = n.cross(t) * if tangent.w < 0.0 { -1.0 } else { 1.0 };
        let texel = self.texture.sample(uv) * 2.0 - Vec3::ONE;
        let local = texel * Vec3::new(self.scale, self.scale, 1.0);
        let Some(bent) = (t * local.x + b * local.y + n * local.z).try_normalize() else {
            return n;
        };
        let cosine = bent.dot(geometric);
        if cosine >= MIN_COSINE_TO_SURFACE {
            return bent;
        }
        (bent + geometric * (MIN_COSINE_TO_SURFACE - cosine))
            .try_normalize()
            .unwrap_or(n)
    }
}

/// MikkTSpace tangents for each triangle corner (`[T.x, T.y, T.z, w]`), from `positions`,
/// unit `normals` (one per position; empty: each face's own normal, as glTF asks of a mesh
/// without normals) and `uvs` (glTF's, v down). A corner MikkTSpace leaves without a tangent
/// (a degenerate face with no neighbour to borrow from) gets (1, 0, 0, 1).
pub fn mikktspace_tangents(
    positions: &[Vec3],
    normals: &[Vec3],
    uvs: &[Vec2],
    triangles: &[[u32; 3]],
) -> Vec<[Vec4; 3]> {
    let mut geometry = Corners {
        positions,
        normals,
        uvs,
        triangles,
        tangents: vec![[Vec4::new(1.0, 0.0, 0.0, 1.0); 3]; triangles.len()],
    };
    // The error type has no values: generation cannot fail.
    let _ = bevy_mikktspace::generate_tangents(&mut geometry);
    geometry.tangents
}

struct Corners<'a> {
    positions: &'a [Vec3],
    normals: &'a [Vec3],
    uvs: &'a [Vec2],
    triangles: &'a [[u32; 3]],
    tangents: Vec<[Vec4; 3]>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, corner: usize) -> usize {
        self.triangles[face][corner] as usize
    }
}

impl bevy_mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.triangles.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.vertex(face, vert)].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        let n = self.normals.get(self.vertex(face, vert)).copied();
        match n {
            Some(n) if n != Vec3::ZERO => n.to_array(),
            _ => {
                let [a, b, c] = self.triangles[face].map(|i| self.positions[i as usize]);
                (b - a).cross(c - a).normalize_or_zero().to_array()
            }
        }
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.uvs[self.vertex(face, vert)];
        [uv.x, 1.0 - uv.y]
    }
    fn set_tangent(
        &mut self,
        tangent_space: Option<bevy_mikktspace::TangentSpace>,
        face: usize,
        vert: usize,
    ) {
        if let Some(space) = tangent_space {
            self.tangents[face][vert] = Vec4::from_array(space.tangent_encoded());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::texture::{Filter, Wrap};

    fn flat_map(texel: Vec3, scale: f32) -> NormalMap {
        NormalMap {
            texture: Arc::new(Texture::new(
                1,
                1,
                vec![texel],
                [Wrap::Repeat; 2],
                Filter::Nearest,
            )),
            scale,
        }
    }

    /// A quad in z = 0 with u along +x and v along −y (glTF's v down the image): the tangent is
    /// +x and the bitangent (w·N × T) +y, "up" in the image, where the map's green points.
    #[test]
    fn mikktspace_on_a_quad_gives_u_and_image_up() {
        let positions = [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        let uvs = [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ];
        for normals in [vec![Vec3::Z; 4], Vec::new()] {
            let tangents = mikktspace_tangents(&positions, &normals, &uvs, &[[0, 1, 2], [0, 2, 3]]);
            for t in tangents.iter().flatten() {
                assert!((t.truncate() - Vec3::X).length() < 1e-6, "{t}");
                assert_eq!(t.w, 1.0);
                assert_eq!(Vec3::Z.cross(t.truncate()) * t.w, Vec3::Y);
            }
        }
        // Mirrored UVs (u along −x) flip the tangent and keep the bitangent image-up: w = −1.
        let mirrored: Vec<Vec2> = uvs.iter().map(|uv| Vec2::new(1.0 - uv.x, uv.y)).collect();
        let tangents = mikktspace_tangents(&positions, &[Vec3::Z; 4], &mirrored, &[[0, 1, 2]]);
        for t in &tangents[0] {
            assert!((t.truncate() + Vec3::X).length() < 1e-6, "{t}");
            assert_eq!(t.w, -1.0);
        }
    }

    /// The flat texel (0.5, 0.5, 1) keeps the normal (to the texel's 8-bit rounding, here
    /// exact: the test's texel is exactly 0.5); a tilted one turns it by the texel's angle
    /// about the frame; scale multiplies x and y only.
    #[test]
    fn a_texel_bends_the_normal_in_the_tangent_frame() {
        let (n, t) = (Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0));
        let flat = flat_map(Vec3::new(0.5, 0.5, 1.0), 1.0);
        assert_eq!(flat.bend(n, t, n, Vec2::ZERO), Vec3::Z);
        // (x, y, z) = (0.6, 0, 0.8): 36.87° towards +x (T).
        let tilted = flat_map(Vec3::new(0.8, 0.5, 0.9), 1.0);
        let got = tilted.bend(n, t, n, Vec2::ZERO);
        assert!((got - Vec3::new(0.6, 0.0, 0.8)).length() < 1e-6, "{got}");
        // The bitangent's sign: green up is +y with w = 1, −y with w = −1.
        let up = flat_map(Vec3::new(0.5, 0.8, 0.9), 1.0);
        assert!((up.bend(n, t, n, Vec2::ZERO) - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-6);
        let flipped = Vec4::new(1.0, 0.0, 0.0, -1.0);
        assert!((up.bend(n, flipped, n, Vec2::ZERO) - Vec3::new(0.0, -0.6, 0.8)).length() < 1e-6);
        // scale 0.5: (0.3, 0, 0.8) normalised.
        let half = flat_map(Vec3::new(0.8, 0.5, 0.9), 0.5);
        let want = Vec3::new(0.3, 0.0, 0.8).normalize();
        assert!((half.bend(n, t, n, Vec2::ZERO) - want).length() < 1e-6);
    }

    /// A texel lying in the surface plane is lifted to the minimum cosine, not left at the
    /// horizon; a tangent along the normal leaves the normal as it is.
    #[test]
    fn a_bent_normal_stays_above_the_surface() {
        let (n, t) = (Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0));
        let sideways = flat_map(Vec3::new(1.0, 0.5, 0.5), 1.0);
        let got = sideways.bend(n, t, n, Vec2::ZERO);
        assert!((got.length() - 1.0).abs() < 1e-6);
        assert!(got.dot(n) >= MIN_COSINE_TO_SURFACE * 0.999, "{got}");
        assert!(got.x > 0.99, "{got}");
        let along = Vec4::new(0.0, 0.0, 1.0, 1.0);
        assert_eq!(sideways.bend(n, along, n, Vec2::ZERO), n);
    }
}
