//! Four rays from one origin against one primitive at once, in vector lanes: a pixel's camera
//! rays share their origin and mostly their primitives, so a leaf of the tree tests each of its
//! primitives against four of them in one pass instead of four.
//!
//! Each lane performs [`Primitive::crossing`]'s operations in the same order ([`super::lanes`]),
//! so its ray parameter and coordinates are the one-ray test's bit for bit; what the scalar test
//! works out once per ray and the rays share (the origin's offset from the primitive, the
//! products of two fixed vectors) is worked out once for all four, which gives the same bits.
//! Where the scalar test returns early (a ray parallel to a plane, a degenerate determinant,
//! a point outside), the lane is computed all the same and its result replaced by a miss.

use super::lanes::{along, cross, cross_from, dot, dot_lanes, Vec3x4};
use super::primitive::Primitive;
use glam::{Vec3, Vec4};

/// Four rays from `origin`, their unit directions axis by axis.
#[derive(Clone, Copy, Debug)]
pub(super) struct RayLanes {
    pub origin: Vec3,
    pub direction: Vec3x4,
}

impl RayLanes {
    pub fn new(origin: Vec3, directions: [Vec3; 4]) -> Self {
        let axis = |k: usize| Vec4::from_array(directions.map(|d| d[k]));
        RayLanes {
            origin,
            direction: [axis(0), axis(1), axis(2)],
        }
    }
}

/// Each lane's crossing of `primitive` before the `(tmin, tmax)` test of
/// [`Primitive::crossing`]: the ray parameter (+∞ where the primitive's test misses) and the
/// coordinates (0 on a miss, and for spheres and disks), bit for bit the one-ray test's.
/// `tmin` is the rays' start (a sphere's far root is taken where the near one is not past it).
#[inline]
pub(super) fn crossings(primitive: &Primitive, rays: &RayLanes, tmin: f32) -> (Vec4, [Vec4; 2]) {
    let (o, d) = (rays.origin, rays.direction);
    let miss = |keep: glam::BVec4A, t: Vec4, coordinates: [Vec4; 2]| {
        let inf = Vec4::INFINITY;
        (
            Vec4::select(keep, t, inf),
            coordinates.map(|c| Vec4::select(keep, c, Vec4::ZERO)),
        )
    };
    match *primitive {
        Primitive::Sphere { center, radius } => {
            let oc = o - center;
            let b = dot(d, oc);
            let [dx, dy, dz] = d;
            let w = [oc.x - dx * b, oc.y - dy * b, oc.z - dz * b];
            let h = radius * radius - dot_lanes(w, w);
            let root = h.sqrt();
            let near = -b - root;
            let t = Vec4::select(near.cmpgt(Vec4::splat(tmin)), near, -b + root);
            miss(!h.cmplt(Vec4::ZERO), t, [Vec4::ZERO; 2])
        }
        Primitive::Parallelogram {
            corner,
            u,
            v,
            inv_norm2,
        } => {
            let n = u.cross(v);
            let denominator = dot(d, n);
            let t = n.dot(corner - o) / denominator;
            let w = along(d, o, t, corner);
            let a = dot(cross(w, v), n) * inv_norm2;
            let b = dot(cross_from(u, w), n) * inv_norm2;
            let inside = unit(a) & unit(b);
            miss(denominator.cmpne(Vec4::ZERO) & inside, t, [a, b])
        }
        Primitive::Disk {
            center,
            normal,
            radius,
        } => {
            let denominator = dot(d, normal);
            let t = normal.dot(center - o) / denominator;
            let w = along(d, o, t, center);
            let [wx, wy, wz] = w;
            let across = dot(w, normal);
            let in_plane = [
                wx - across * normal.x,
                wy - across * normal.y,
                wz - across * normal.z,
            ];
            let within = dot_lanes(in_plane, in_plane).cmple(Vec4::splat(radius * radius));
            miss(denominator.cmpne(Vec4::ZERO) & within, t, [Vec4::ZERO; 2])
        }
        Primitive::Triangle { v0, e1, e2, .. } => {
            let p = cross(d, e2);
            let det = dot(p, e1);
            let regular = det.cmpne(Vec4::ZERO) & det.abs().cmplt(Vec4::INFINITY);
            let inv = Vec4::ONE / det;
            let s = o - v0;
            let b1 = dot(p, s) * inv;
            let q = s.cross(e1);
            let b2 = dot(d, q) * inv;
            // The scalar test's own conditions, negated (a NaN b2 passes them).
            let outside = b2.cmplt(Vec4::ZERO) | (b1 + b2).cmpgt(Vec4::ONE);
            let inside = unit(b1) & !outside;
            miss(regular & inside, e2.dot(q) * inv, [b1, b2])
        }
    }
}

/// The lanes in [0, 1] (as `(0.0..=1.0).contains`: NaN is not).
#[inline(always)]
fn unit(x: Vec4) -> glam::BVec4A {
    x.cmpge(Vec4::ZERO) & x.cmple(Vec4::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_numbers as random;
    use obvhs::ray::Ray;

    /// Asserts that each lane's crossing of four rays from `origin` is the one-ray test's, bit
    /// for bit (`crossing` applies (tmin, tmax) after the test; so does the lanes' caller).
    fn compare_lanes(primitive: &Primitive, origin: Vec3, directions: [Vec3; 4], case: &str) {
        let (t, [a, b]) = crossings(primitive, &RayLanes::new(origin, directions), 0.0);
        for (lane, &d) in directions.iter().enumerate() {
            let alone = primitive.crossing(&Ray::new(origin.into(), d.into(), 0.0, f32::INFINITY));
            let laned = if t[lane] > 0.0 && t[lane] < f32::INFINITY {
                (t[lane], [a[lane], b[lane]])
            } else {
                (f32::INFINITY, [0.0; 2])
            };
            assert_eq!(
                (laned.0.to_bits(), laned.1.map(f32::to_bits)),
                (alone.t.to_bits(), alone.coordinates.map(f32::to_bits)),
                "{case}, lane {lane}, {primitive:?}"
            );
        }
    }

    /// The lanes at the scalar tests' exact bounds: a triangle hit where b1 + b2 is exactly 1
    /// and on its edges b1 = 0 and b2 = 0, a disk at exactly its radius, a parallelogram at
    /// a = 1 and b = 0 (and points just outside each), and rays in their plane: each lane as
    /// the one-ray test gives it.
    #[test]
    fn lanes_at_the_bounds_are_the_one_ray_test() {
        let down = -Vec3::Z;
        let cases: [(Primitive, [Vec3; 4]); 3] = [
            (
                Primitive::Triangle {
                    v0: Vec3::ZERO,
                    e1: Vec3::X,
                    e2: Vec3::Y,
                    triangle: 0,
                },
                [
                    Vec3::new(0.5, 0.5, 1.0),
                    Vec3::new(0.0, 0.25, 1.0),
                    Vec3::new(0.25, 0.0, 1.0),
                    Vec3::new(0.75, 0.5, 1.0),
                ],
            ),
            (
                Primitive::Disk {
                    center: Vec3::ZERO,
                    normal: Vec3::Z,
                    radius: 1.0,
                },
                [
                    Vec3::new(1.0, 0.0, 1.0),
                    Vec3::new(0.0, -1.0, 1.0),
                    Vec3::new(0.5, 0.5, 1.0),
                    Vec3::new(1.0, 0.0078125, 1.0),
                ],
            ),
            (
                Primitive::parallelogram(Vec3::ZERO, Vec3::X, Vec3::Y),
                [
                    Vec3::new(1.0, 0.5, 1.0),
                    Vec3::new(0.5, 0.0, 1.0),
                    Vec3::new(1.0, 1.0, 1.0),
                    Vec3::new(1.0078125, 0.5, 1.0),
                ],
            ),
        ];
        for (primitive, starts) in cases {
            // From each start, rays straight down and one in the plane (parallel to it).
            for (k, &start) in starts.iter().enumerate() {
                let directions = [down, down, Vec3::X, down];
                compare_lanes(&primitive, start, directions, &format!("start {k}"));
            }
            // The first three starts are hits at the bound; the fourth misses.
            let hits: Vec<bool> = starts
                .iter()
                .map(|&s| primitive.intersect(&Ray::new(s.into(), down.into(), 0.0, 9.0)) < 9.0)
                .collect();
            assert_eq!(hits, [true, true, true, false], "{primitive:?}");
        }
    }

    /// Every lane's crossing is the one-ray test's bit for bit (ray parameter and
    /// coordinates, hits and misses) for spheres, parallelograms, disks and triangles: rays
    /// aimed at and around each (edges and corners within rounding), some parallel to its
    /// plane, from inside a sphere, and triangles that are degenerate; and a shadow ray's
    /// test (`Primitive::blocks`) says what the crossing says, with the span ending before,
    /// at and after the hit.
    #[test]
    fn each_lane_is_the_one_ray_test_bit_for_bit() {
        let mut next = random();
        fn point(next: &mut dyn FnMut() -> f32, scale: f32) -> Vec3 {
            Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * scale
        }
        let (mut hits, mut misses, mut parallel, mut edges) = ([0; 4], [0; 4], 0, 0);
        for round in 0..6000 {
            let kind = round % 4;
            let base = point(&mut next, 6.0);
            let (e1, e2) = (point(&mut next, 2.0), point(&mut next, 2.0));
            let primitive = match kind {
                0 => Primitive::Sphere {
                    center: base,
                    radius: 0.1 + next(),
                },
                1 => Primitive::parallelogram(base, e1, e2),
                2 => Primitive::Disk {
                    center: base,
                    normal: e1.normalize(),
                    radius: 0.1 + next(),
                },
                _ => Primitive::Triangle {
                    v0: base,
                    // Every 10th one degenerate (its edges parallel).
                    e1,
                    e2: if round % 40 == 3 { e1 * 2.0 } else { e2 },
                    triangle: 0,
                },
            };
            let origin = if kind == 0 && round % 12 == 0 {
                base // inside the sphere
            } else {
                point(&mut next, 12.0)
            };
            // Aimed at points on and near the primitive: its base, or base + a·e1 + b·e2 for
            // a, b around [0, 1] (some exactly 0 or 1: the edges).
            let directions: [Vec3; 4] = std::array::from_fn(|lane| {
                let pick = |next: &mut dyn FnMut() -> f32| match (round + lane) % 5 {
                    0 => 0.0,
                    1 => 1.0,
                    _ => next() * 1.4 - 0.2,
                };
                let (a, b) = (pick(&mut next), pick(&mut next));
                let target = base + e1 * a + e2 * b;
                let mut d = (target - origin).normalize();
                if (round + lane) % 23 == 0 && kind != 0 {
                    // Parallel to the plane: no component along its normal.
                    let n = match primitive {
                        Primitive::Disk { normal, .. } => normal,
                        _ => e1.cross(e2).normalize(),
                    };
                    d = (d - n * n.dot(d)).normalize();
                }
                d
            });
            compare_lanes(&primitive, origin, directions, &format!("round {round}"));
            for (lane, &direction) in directions.iter().enumerate() {
                let ray = Ray::new(origin.into(), direction.into(), 0.0, f32::INFINITY);
                let alone = primitive.crossing(&ray);
                if alone.t.is_finite() {
                    hits[kind] += 1;
                    edges += alone.coordinates.iter().any(|&c| c == 0.0 || c == 1.0) as u32;
                } else {
                    misses[kind] += 1;
                }
                parallel += ((round + lane) % 23 == 0) as u32;
                // A shadow ray's test agrees with the crossing, at and around its ray
                // parameter: short of it, exactly at it (not before tmax), just past it.
                let t = alone.t;
                let past = if t.is_finite() {
                    f32::from_bits(t.to_bits() + 1)
                } else {
                    t
                };
                let spans = [(0.0, f32::INFINITY), (0.0, t), (0.0, past), (t * 0.5, 2.0)];
                for (tmin, tmax) in spans {
                    let ray = Ray::new(origin.into(), direction.into(), tmin, tmax);
                    let expected = primitive.intersect(&ray) < tmax;
                    assert_eq!(
                        primitive.blocks(&ray),
                        expected,
                        "round {round}, lane {lane}"
                    );
                }
            }
        }
        // Each kind both hit and missed often; edges and parallel rays among them.
        assert!(
            hits.iter().chain(&misses).all(|&n| n > 500) && edges > 50 && parallel > 500,
            "{hits:?} {misses:?} {edges} {parallel}"
        );
    }
}
