//! Three-component vectors four at a time, axis by axis (`[x, y, z]`, each a [`Vec4`] of four
//! lanes), with `glam::Vec3`'s own operations in its own order, so that each lane's value is
//! the scalar one bit for bit: `Vec3::dot` sums (x + y) + z, `Vec3::cross` takes
//! `a.y·b.z − b.y·a.z` and so on (a product is the same either way round; a difference is not).

use glam::{Vec3, Vec4};

/// Four vectors, axis by axis.
pub(crate) type Vec3x4 = [Vec4; 3];

/// `a · b` lane by lane, for `b` the same in every lane, summed as `Vec3::dot` sums.
#[inline(always)]
pub(crate) fn dot([ax, ay, az]: Vec3x4, b: Vec3) -> Vec4 {
    ax * b.x + ay * b.y + az * b.z
}

/// `a · b` lane by lane.
#[inline(always)]
pub(crate) fn dot_lanes([ax, ay, az]: Vec3x4, [bx, by, bz]: Vec3x4) -> Vec4 {
    ax * bx + ay * by + az * bz
}

/// `a × b` lane by lane, for `b` the same in every lane, as `Vec3::cross` forms it.
#[inline(always)]
pub(crate) fn cross([ax, ay, az]: Vec3x4, b: Vec3) -> Vec3x4 {
    [
        ay * b.z - az * b.y,
        az * b.x - ax * b.z,
        ax * b.y - ay * b.x,
    ]
}

/// `a × b` lane by lane, for `a` the same in every lane, as `Vec3::cross` forms it.
#[inline(always)]
pub(crate) fn cross_from(a: Vec3, [bx, by, bz]: Vec3x4) -> Vec3x4 {
    [
        a.y * bz - by * a.z,
        a.z * bx - bz * a.x,
        a.x * by - bx * a.y,
    ]
}

/// `o + d·t − c` lane by lane (`o` and `c` the same in every lane), as `Vec3` forms it:
/// the point at `t` along the ray (o, d), relative to `c`.
#[inline(always)]
pub(crate) fn along([dx, dy, dz]: Vec3x4, o: Vec3, t: Vec4, c: Vec3) -> Vec3x4 {
    [
        (dx * t + o.x) - c.x,
        (dy * t + o.y) - c.y,
        (dz * t + o.z) - c.z,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each lane is `Vec3`'s own operation bit for bit, on values whose rounding depends on
    /// the order (mixed magnitudes and signs).
    #[test]
    fn each_lane_is_vec3_bit_for_bit() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let unit = (x >> 40) as f32 / (1u64 << 24) as f32 - 0.5;
            unit * [1e-3, 1.0, 7e3][(x % 3) as usize]
        };
        let mut vector = || Vec3::new(next(), next(), next());
        for _ in 0..2000 {
            let (b, o, c) = (vector(), vector(), vector());
            let t = Vec4::new(vector().x, vector().y, vector().z, vector().x);
            let a: [Vec3; 4] = std::array::from_fn(|_| vector());
            let lanes: Vec3x4 = [0, 1, 2].map(|k| Vec4::from_array(a.map(|v| v[k])));
            let lanes_b: Vec3x4 = [b.x, b.y, b.z].map(Vec4::splat);
            let (d, dl) = (dot(lanes, b), dot_lanes(lanes, lanes_b));
            let (cr, cf) = (cross(lanes, b), cross_from(b, lanes));
            let p = along(lanes, o, t, c);
            for (i, v) in a.iter().enumerate() {
                assert_eq!(d[i].to_bits(), v.dot(b).to_bits());
                assert_eq!(dl[i].to_bits(), v.dot(b).to_bits());
                let (expected, reversed) = (v.cross(b), b.cross(*v));
                let point = o + *v * t[i] - c;
                for k in 0..3 {
                    assert_eq!(cr[k][i].to_bits(), expected[k].to_bits());
                    assert_eq!(cf[k][i].to_bits(), reversed[k].to_bits());
                    assert_eq!(p[k][i].to_bits(), point[k].to_bits());
                }
            }
        }
    }
}
