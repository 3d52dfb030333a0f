//! A pinhole camera with vertical field of view `fov_y`, square pixels and aspect W/H.
//! Pixel (x, y), row 0 at the top, covers [x, x+1) × [y, y+1); image right is `forward × up`.

use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    /// tan(fov_y / 2): half the image-plane height at unit distance.
    pub tan_half_fov: f32,
}

/// The smallest sine of the angle between the view direction and `up`: a normalised direction
/// carries a rounding error of a few 2⁻²⁴, so an `up` parallel to the view (looking straight
/// down with up = +y) leaves a cross product of that size pointing anywhere, whichever way the
/// view is turned; 1e-5 is 100× above it and refuses only an `up` within 0.0006° of the view.
pub const MIN_UP_SINE: f32 = 1e-5;

impl Camera {
    /// A camera at `position` looking at `look_at`; `None` when the view direction is zero or
    /// parallel to `up`: when the sine of the angle between them is below [`MIN_UP_SINE`].
    pub fn look_at(position: Vec3, look_at: Vec3, up: Vec3, fov_y_degrees: f32) -> Option<Self> {
        let forward = (look_at - position).try_normalize()?;
        let side = forward.cross(up.try_normalize()?);
        if side.length() < MIN_UP_SINE {
            return None;
        }
        let right = side.try_normalize()?;
        Some(Camera {
            position,
            forward,
            right,
            up: right.cross(forward),
            tan_half_fov: (fov_y_degrees.to_radians() * 0.5).tan(),
        })
    }

    /// The unit direction through image point (px, py) in pixels of a `width × height` image.
    #[inline(always)]
    pub fn direction(&self, px: f32, py: f32, width: u32, height: u32) -> Vec3 {
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * px / width as f32 - 1.0) * self.tan_half_fov * aspect;
        let sy = (1.0 - 2.0 * py / height as f32) * self.tan_half_fov;
        (self.forward + self.right * sx + self.up * sy).normalize()
    }

    /// [`direction`](Self::direction) through N image points at once (x and y lanes), bit
    /// for bit, in a loop the compiler can run in vector lanes.
    #[inline(always)]
    pub fn directions<const N: usize>(
        &self,
        (px, py): ([f32; N], [f32; N]),
        width: u32,
        height: u32,
    ) -> [Vec3; N] {
        // A loop, as in `SceneGeometry::first_primitives`: no closure for the compiler to keep
        // out of line.
        let mut out = [Vec3::ZERO; N];
        for (i, d) in out.iter_mut().enumerate() {
            *d = self.direction(px[i], py[i], width, height);
        }
        out
    }

    /// The image point (px, py) a world point projects to, if it is in front of the camera.
    pub fn project(&self, point: Vec3, width: u32, height: u32) -> Option<(f32, f32)> {
        let d = point - self.position;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let aspect = width as f32 / height as f32;
        let sx = d.dot(self.right) / (z * self.tan_half_fov * aspect);
        let sy = d.dot(self.up) / (z * self.tan_half_fov);
        Some((
            (sx + 1.0) * 0.5 * width as f32,
            (1.0 - sy) * 0.5 * height as f32,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_inverts_direction() {
        let cam = Camera::look_at(Vec3::new(0.0, 1.0, 6.0), Vec3::ZERO, Vec3::Y, 40.0).unwrap();
        let d = cam.direction(37.5, 12.25, 64, 48);
        let (x, y) = cam.project(cam.position + d * 3.0, 64, 48).unwrap();
        // Tolerance: f32 round trip through a normalisation and a division, ~1e-5 of 64 px.
        assert!(
            (x - 37.5).abs() < 1e-3 && (y - 12.25).abs() < 1e-3,
            "{x} {y}"
        );
        assert!(cam.right.x > 0.99, "image right is forward × up (+x here)");
    }

    #[test]
    fn parallel_up_is_rejected() {
        assert!(Camera::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y, 40.0).is_none());
        assert!(Camera::look_at(Vec3::ONE, Vec3::ONE, Vec3::Y, 40.0).is_none());
    }
}
