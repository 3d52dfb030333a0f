//! Textures fixed in the scene: a linear RGB image looked up at a surface point's (u, v), with
//! glTF's sampler: nearest or bilinear filtering, and repeat, mirrored-repeat or clamp-to-edge
//! wrapping per axis. (u, v) = (0, 0) is the image's top-left corner, as in glTF. A texture may
//! carry an affine map of its coordinates (glTF's `KHR_texture_transform`), applied before the
//! lookup. A texture is part of the scene, not of the lighting, so every basis term stays
//! linear. (Normal maps are textures too: `geometry` reads them.)

use glam::{Affine2, Vec2, Vec3};

/// How a coordinate outside [0, 1] is brought back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// How a texel value is read between texel centres.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    Bilinear,
}

/// A linear RGB texture, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<Vec3>,
    pub wrap: [Wrap; 2],
    pub filter: Filter,
    /// Where a surface's (u, v) is looked up: `transform · (u, v)` (identity unless set).
    pub transform: Affine2,
}

impl Texture {
    /// # Panics
    /// If `texels` does not hold `width × height` values or either side is zero.
    pub fn new(
        width: usize,
        height: usize,
        texels: Vec<Vec3>,
        wrap: [Wrap; 2],
        filter: Filter,
    ) -> Self {
        assert!(
            width > 0 && height > 0 && texels.len() == width * height,
            "texture size"
        );
        Texture {
            width,
            height,
            texels,
            wrap,
            filter,
            transform: Affine2::IDENTITY,
        }
    }

    /// glTF's `KHR_texture_transform`: `T(offset) · R(rotation) · S(scale)`, the rotation in
    /// radians, counter-clockwise in glTF's v-down UV space: `u' = u cos + v sin`,
    /// `v' = −u sin + v cos`. (That is what Blender, Babylon.js and three.js compute; the
    /// extension's GLSL listing has the transpose, glTF issue #1563.)
    pub fn with_uv_transform(mut self, offset: Vec2, rotation: f32, scale: Vec2) -> Self {
        let (sin, cos) = rotation.sin_cos();
        let rotate = glam::Mat2::from_cols(Vec2::new(cos, -sin), Vec2::new(sin, cos));
        self.transform =
            Affine2::from_mat2_translation(rotate * glam::Mat2::from_diagonal(scale), offset);
        self
    }

    /// The value at `uv`: the texel containing it (nearest), or the bilinear mix of the four
    /// texels whose centres surround it, each index wrapped by its axis' mode.
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let uv = self.transform.transform_point2(uv);
        let (x, y) = (uv.x * self.width as f32, uv.y * self.height as f32);
        match self.filter {
            Filter::Nearest => self.texel(x.floor() as i64, y.floor() as i64),
            Filter::Bilinear => {
                let (fx, fy) = (x - 0.5, y - 0.5);
                let (x0, y0) = (fx.floor(), fy.floor());
                let (tx, ty) = (fx - x0, fy - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let top = self.texel(x0, y0) * (1.0 - tx) + self.texel(x0 + 1, y0) * tx;
                let bottom = self.texel(x0, y0 + 1) * (1.0 - tx) + self.texel(x0 + 1, y0 + 1) * tx;
                top * (1.0 - ty) + bottom * ty
            }
        }
    }

    fn texel(&self, x: i64, y: i64) -> Vec3 {
        let x = wrap(x, self.width, self.wrap[0]);
        let y = wrap(y, self.height, self.wrap[1]);
        self.texels[y * self.width + x]
    }
}

/// Index `i` brought into 0 … n−1 by `mode` (a NaN coordinate arrives as 0 through `as i64`).
fn wrap(i: i64, n: usize, mode: Wrap) -> usize {
    let n = n as i64;
    let i = match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let period = i.rem_euclid(2 * n);
            if period < n {
                period
            } else {
                2 * n - 1 - period
            }
        }
    };
    i as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(filter: Filter, wrap: Wrap) -> Texture {
        // 4×1: 0, 1, 2, 3 in every channel.
        Texture::new(
            4,
            1,
            (0..4).map(|i| Vec3::splat(i as f32)).collect(),
            [wrap; 2],
            filter,
        )
    }

    #[test]
    fn nearest_reads_the_texel_under_the_point() {
        let t = ramp(Filter::Nearest, Wrap::Repeat);
        assert_eq!(t.sample(Vec2::new(0.1, 0.5)), Vec3::splat(0.0));
        assert_eq!(t.sample(Vec2::new(0.6, 0.5)), Vec3::splat(2.0));
        assert_eq!(t.sample(Vec2::new(1.1, 0.5)), Vec3::splat(0.0), "repeat");
        assert_eq!(
            ramp(Filter::Nearest, Wrap::ClampToEdge).sample(Vec2::new(1.7, 0.5)),
            Vec3::splat(3.0)
        );
        assert_eq!(
            ramp(Filter::Nearest, Wrap::MirroredRepeat).sample(Vec2::new(1.1, 0.5)),
            Vec3::splat(3.0)
        );
        assert_eq!(
            ramp(Filter::Nearest, Wrap::MirroredRepeat).sample(Vec2::new(-0.1, 0.5)),
            Vec3::splat(0.0)
        );
    }

    /// Between centres the value is linear: at u = (i + 0.5 + t)/4 it is i + t (exact in f32 for
    /// these binary fractions), and at a centre it is the texel itself.
    #[test]
    fn bilinear_interpolates_between_texel_centres() {
        let t = ramp(Filter::Bilinear, Wrap::ClampToEdge);
        for (u, want) in [
            (0.125, 0.0),
            (0.375, 1.0),
            (0.25, 0.5),
            (0.5, 1.5),
            (0.6875, 2.25),
            (0.99, 3.0),
        ] {
            assert_eq!(t.sample(Vec2::new(u, 0.5)), Vec3::splat(want), "u = {u}");
        }
        // Repeat wraps the last texel into the first across the edge: halfway is 1.5.
        assert_eq!(
            ramp(Filter::Bilinear, Wrap::Repeat).sample(Vec2::new(1.0, 0.5)),
            Vec3::splat(1.5)
        );
    }

    /// An offset moves the lookup, a scale shrinks it, and a rotation of 90° takes (u, v) to
    /// (v, −u).
    #[test]
    fn the_uv_transform_is_offset_rotation_scale() {
        let t = ramp(Filter::Nearest, Wrap::Repeat);
        // Offset: u = 0.1 + 0.5 reads texel 2.
        let shifted = t
            .clone()
            .with_uv_transform(Vec2::new(0.5, 0.0), 0.0, Vec2::ONE);
        assert_eq!(shifted.sample(Vec2::new(0.1, 0.5)), Vec3::splat(2.0));
        // Scale: u = 0.9 × 0.5 = 0.45 reads texel 1.
        let scaled = t
            .clone()
            .with_uv_transform(Vec2::ZERO, 0.0, Vec2::new(0.5, 1.0));
        assert_eq!(scaled.sample(Vec2::new(0.9, 0.5)), Vec3::splat(1.0));
        // Rotation by 90°: (u, v) → (u cos + v sin, −u sin + v cos) = (v, −u).
        let turned = t.with_uv_transform(Vec2::ZERO, std::f32::consts::FRAC_PI_2, Vec2::ONE);
        let m = turned.transform;
        let p = m.transform_point2(Vec2::new(0.3, 0.6));
        assert!((p - Vec2::new(0.6, -0.3)).length() < 1e-6, "{p}");
        assert_eq!(turned.sample(Vec2::new(0.3, 0.6)), Vec3::splat(2.0));
    }
}
