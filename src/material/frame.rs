//! An orthonormal shading frame built from a unit normal (Duff et al. 2017, "Building an
//! Orthonormal Basis, Revisited": branchless and continuous except at one sign flip).

use glam::Vec3;

/// `world_from_local` has columns (tangent, bitangent, normal).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub tangent: Vec3,
    pub bitangent: Vec3,
    pub normal: Vec3,
}

impl Frame {
    /// A frame whose z axis is the unit vector `normal`.
    pub fn from_normal(normal: Vec3) -> Self {
        let sign = 1.0f32.copysign(normal.z);
        let a = -1.0 / (sign + normal.z);
        let b = normal.x * normal.y * a;
        Frame {
            tangent: Vec3::new(
                1.0 + sign * normal.x * normal.x * a,
                sign * b,
                -sign * normal.x,
            ),
            bitangent: Vec3::new(b, sign + normal.y * normal.y * a, -normal.y),
            normal,
        }
    }

    #[inline]
    pub fn local_from_world(&self, v: Vec3) -> Vec3 {
        Vec3::new(
            v.dot(self.tangent),
            v.dot(self.bitangent),
            v.dot(self.normal),
        )
    }

    #[inline]
    pub fn world_from_local(&self, v: Vec3) -> Vec3 {
        self.tangent * v.x + self.bitangent * v.y + self.normal * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_orthonormal_and_round_trips() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
            Vec3::new(0.0, 0.0, -1.0),
        ] {
            let f = Frame::from_normal(n);
            // Tolerance: a few f32 roundings of unit-length products (u = 6e-8), with margin.
            assert!(
                (f.tangent.length() - 1.0).abs() < 1e-6
                    && (f.bitangent.length() - 1.0).abs() < 1e-6
            );
            assert!(f.tangent.dot(f.bitangent).abs() < 1e-6 && f.tangent.dot(n).abs() < 1e-6);
            assert!(
                f.tangent.cross(f.bitangent).dot(n) > 0.999_999,
                "right-handed for {n}"
            );
            let v = Vec3::new(0.2, -0.7, 0.4);
            assert!(
                (f.world_from_local(f.local_from_world(v)) - v)
                    .abs()
                    .max_element()
                    < 1e-6
            );
        }
    }
}
