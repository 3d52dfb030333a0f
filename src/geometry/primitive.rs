//! The primitives the BVH holds: exact spheres, parallelograms, disks (area lights) and single
//! triangles.
//! `intersect` returns the ray parameter of the nearest hit in (tmin, tmax), or +∞; `crossing`
//! also where on the primitive it lies.

use glam::{Vec3, Vec3A};
use obvhs::{aabb::Aabb, ray::Ray, Boundable};

#[derive(Clone, Copy, Debug)]
pub enum Primitive {
    Sphere {
        center: Vec3,
        radius: f32,
    },
    /// `corner + a·u + b·v` for a, b in [0, 1]; `inv_norm2` is 1/|u × v|², computed once
    /// ([`Primitive::parallelogram`]): a division less per ray, the same bits.
    Parallelogram {
        corner: Vec3,
        u: Vec3,
        v: Vec3,
        inv_norm2: f32,
    },
    /// The disk of `radius` about `center` in the plane of unit `normal`.
    Disk {
        center: Vec3,
        normal: Vec3,
        radius: f32,
    },
    /// Triangle `triangle` of the mesh of shape `shape`, stored as v0 and two edges.
    Triangle {
        v0: Vec3,
        e1: Vec3,
        e2: Vec3,
        triangle: u32,
    },
}

/// Where a ray meets a primitive: the ray parameter `t` (+∞ on a miss) and the primitive's
/// own coordinates of the point, `(a, b)` of a parallelogram's `corner + a·u + b·v` or the
/// barycentrics `(b1, b2)` of a triangle (0 for spheres and disks). The closest hit keeps
/// them, so that its hit record ([`Primitive::local_hit`]) needs no second intersection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    pub t: f32,
    pub coordinates: [f32; 2],
}

/// A ray's first hit as a primitive (its index among the scene's) and where on it: what a
/// walk of the tree finds, handed back to [`SceneGeometry::hit_at`](super::SceneGeometry::hit_at)
/// for its record ([`SceneGeometry::first_primitives`](super::SceneGeometry::first_primitives)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitiveHit {
    pub(super) id: u32,
    pub(super) crossing: Crossing,
}

impl Crossing {
    pub const MISS: Crossing = Crossing {
        t: f32::INFINITY,
        coordinates: [0.0; 2],
    };
}

/// A primitive and the shape it belongs to.
#[derive(Clone, Copy, Debug)]
pub struct Placed {
    pub primitive: Primitive,
    pub shape: u32,
}

/// Where on a primitive a hit lies, in the primitive's own parameters.
#[derive(Clone, Copy, Debug)]
pub struct LocalHit {
    pub position: Vec3,
    /// Unit geometric normal as the primitive defines it (not yet turned to the viewer).
    pub normal: Vec3,
    /// Triangle barycentrics (b0, b1, b2); unused for other primitives.
    pub barycentric: [f32; 3],
    pub error_scale: f32,
}

impl Primitive {
    /// The parallelogram `corner + a·u + b·v`, a, b in [0, 1].
    pub fn parallelogram(corner: Vec3, u: Vec3, v: Vec3) -> Self {
        Primitive::Parallelogram {
            corner,
            u,
            v,
            inv_norm2: 1.0 / u.cross(v).length_squared(),
        }
    }

    /// The ray parameter of the nearest hit in (`ray.tmin`, `ray.tmax`), or +∞.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> f32 {
        self.crossing(ray).t
    }

    /// Whether `ray` meets the primitive in (`ray.tmin`, `ray.tmax`): `intersect(ray) <
    /// ray.tmax`, with the same ray parameter, but always inlined, so that the coordinates are
    /// dropped (a shadow ray's leaf test: one call per primitive was a tenth of a mesh render's
    /// instructions).
    #[inline(always)]
    pub fn blocks(&self, ray: &Ray) -> bool {
        let (t, _) = self.meets(ray);
        t > ray.tmin && t < ray.tmax
    }

    /// Where `ray` meets the primitive first in (`ray.tmin`, `ray.tmax`): its
    /// [`Crossing`], with t = +∞ on a miss.
    #[inline]
    pub fn crossing(&self, ray: &Ray) -> Crossing {
        let (t, coordinates) = self.meets(ray);
        if t > ray.tmin && t < ray.tmax {
            Crossing { t, coordinates }
        } else {
            Crossing::MISS
        }
    }

    /// The ray parameter of the primitive's own test and the coordinates there, before the
    /// span (`tmin`, `tmax`) is applied ([`crossing`](Self::crossing), [`blocks`](Self::blocks)).
    #[inline(always)]
    fn meets(&self, ray: &Ray) -> (f32, [f32; 2]) {
        let (o, d) = (Vec3::from(ray.origin), Vec3::from(ray.direction));
        match *self {
            Primitive::Sphere { center, radius } => {
                (intersect_sphere(o, d, center, radius, ray.tmin), [0.0; 2])
            }
            Primitive::Parallelogram {
                corner,
                u,
                v,
                inv_norm2,
            } => {
                let (t, a, b) = intersect_parallelogram(o, d, (corner, u, v), inv_norm2);
                (t, [a, b])
            }
            Primitive::Disk {
                center,
                normal,
                radius,
            } => (intersect_disk(o, d, center, normal, radius), [0.0; 2]),
            Primitive::Triangle { v0, e1, e2, .. } => {
                let (t, b1, b2) = intersect_triangle(o, d, v0, e1, e2);
                (t, [b1, b2])
            }
        }
    }

    /// The hit point and normal where the ray (o, d) meets the primitive at `crossing` (its
    /// [`crossing`](Self::crossing) for that ray), recomputed from the primitive's parameters
    /// rather than from `o + t·d`, so that its error scales with the primitive.
    pub fn local_hit(&self, o: Vec3, d: Vec3, crossing: Crossing) -> LocalHit {
        let Crossing {
            t,
            coordinates: [a, b],
        } = crossing;
        match *self {
            Primitive::Sphere { center, radius } => {
                let normal = (o + d * t - center).normalize();
                LocalHit {
                    position: center + normal * radius,
                    normal,
                    barycentric: [1.0, 0.0, 0.0],
                    error_scale: center.abs().max_element() + radius,
                }
            }
            Primitive::Parallelogram { corner, u, v, .. } => LocalHit {
                position: corner + u * a + v * b,
                normal: u.cross(v).normalize(),
                barycentric: [1.0, 0.0, 0.0],
                error_scale: corner.abs().max_element()
                    + u.abs().max_element()
                    + v.abs().max_element(),
            },
            Primitive::Disk {
                center,
                normal,
                radius,
            } => {
                // On the plane: o + t·d with its distance from the plane taken out.
                let p = o + d * t;
                LocalHit {
                    position: p - normal * normal.dot(p - center),
                    normal,
                    barycentric: [1.0, 0.0, 0.0],
                    error_scale: center.abs().max_element() + radius,
                }
            }
            // (a, b) are the barycentrics b1, b2.
            Primitive::Triangle { v0, e1, e2, .. } => LocalHit {
                position: v0 + e1 * a + e2 * b,
                normal: e1.cross(e2).normalize(),
                barycentric: [1.0 - a - b, a, b],
                error_scale: v0.abs().max_element()
                    + e1.abs().max_element()
                    + e2.abs().max_element(),
            },
        }
    }
}

/// Ray–sphere with the discriminant computed as r² − |oc − (oc·d)d|² (Haines et al., Ray Tracing
/// Gems ch. 7), which avoids the cancellation of b² − c far from the sphere. `d` is unit length.
#[inline]
fn intersect_sphere(o: Vec3, d: Vec3, center: Vec3, radius: f32, tmin: f32) -> f32 {
    let oc = o - center;
    let b = oc.dot(d);
    let h = radius * radius - (oc - d * b).length_squared();
    if h < 0.0 {
        return f32::INFINITY;
    }
    let root = h.sqrt();
    let near = -b - root;
    if near > tmin {
        near
    } else {
        -b + root
    }
}

#[inline]
/// Ray–parallelogram. Returns (t, a, b) with the hit at `corner + a·u + b·v`; t = +∞ on a miss.
/// `inv_norm2` is 1/|u × v|².
fn intersect_parallelogram(
    o: Vec3,
    d: Vec3,
    (corner, u, v): (Vec3, Vec3, Vec3),
    inv_norm2: f32,
) -> (f32, f32, f32) {
    let n = u.cross(v);
    let denominator = n.dot(d);
    if denominator == 0.0 {
        return (f32::INFINITY, 0.0, 0.0);
    }
    let t = n.dot(corner - o) / denominator;
    let w = o + d * t - corner;
    let a = w.cross(v).dot(n) * inv_norm2;
    let b = u.cross(w).dot(n) * inv_norm2;
    if (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b) {
        (t, a, b)
    } else {
        (f32::INFINITY, 0.0, 0.0)
    }
}

/// Ray–disk: the plane's t, a miss past the radius.
#[inline]
fn intersect_disk(o: Vec3, d: Vec3, center: Vec3, normal: Vec3, radius: f32) -> f32 {
    let denominator = normal.dot(d);
    if denominator == 0.0 {
        return f32::INFINITY;
    }
    let t = normal.dot(center - o) / denominator;
    let w = o + d * t - center;
    let in_plane = w - normal * normal.dot(w);
    if in_plane.length_squared() <= radius * radius {
        t
    } else {
        f32::INFINITY
    }
}

/// Möller–Trumbore, two-sided. Returns (t, b1, b2); t = +∞ on a miss.
#[inline]
fn intersect_triangle(o: Vec3, d: Vec3, v0: Vec3, e1: Vec3, e2: Vec3) -> (f32, f32, f32) {
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return (f32::INFINITY, 0.0, 0.0);
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let b1 = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return (f32::INFINITY, 0.0, 0.0);
    }
    let q = s.cross(e1);
    let b2 = d.dot(q) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return (f32::INFINITY, 0.0, 0.0);
    }
    (e2.dot(q) * inv, b1, b2)
}

impl Boundable for Placed {
    fn aabb(&self) -> Aabb {
        let (min, max) = match self.primitive {
            Primitive::Sphere { center, radius } => {
                (center - Vec3::splat(radius), center + Vec3::splat(radius))
            }
            Primitive::Parallelogram { corner, u, v, .. } => {
                let points = [corner, corner + u, corner + v, corner + u + v];
                bounds(&points)
            }
            Primitive::Disk {
                center,
                normal,
                radius,
            } => {
                // Per axis the disk reaches r·√(1 − n_axis²) from its centre.
                let extent = (Vec3::ONE - normal * normal).max(Vec3::ZERO);
                let half = Vec3::new(extent.x.sqrt(), extent.y.sqrt(), extent.z.sqrt()) * radius;
                (center - half, center + half)
            }
            Primitive::Triangle { v0, e1, e2, .. } => bounds(&[v0, v0 + e1, v0 + e2]),
        };
        // Pad flat boxes (axis-aligned quads and triangles) by a relative hair so slab tests
        // never divide a zero extent.
        let pad = Vec3::splat(
            (max - min)
                .max_element()
                .max(min.abs().max(max.abs()).max_element())
                * 1e-6,
        );
        Aabb::new(Vec3A::from(min - pad), Vec3A::from(max + pad))
    }
}

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    let min = points.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
    let max = points.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
    (min, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: Vec3, d: Vec3) -> Ray {
        Ray::new(
            Vec3A::from(o),
            Vec3A::from(d.normalize()),
            0.0,
            f32::INFINITY,
        )
    }

    #[test]
    fn sphere_hit_from_outside_and_inside() {
        let s = Primitive::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        };
        assert!((s.intersect(&ray(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z)) - 4.0).abs() < 1e-6);
        assert!((s.intersect(&ray(Vec3::ZERO, Vec3::X)) - 1.0).abs() < 1e-6);
        assert_eq!(
            s.intersect(&ray(Vec3::new(0.0, 2.0, 5.0), -Vec3::Z)),
            f32::INFINITY
        );
    }

    #[test]
    fn sphere_far_away_is_accurate() {
        // b² − c would lose all digits here (|oc|² = 1e8, r² = 1); the stable form keeps them.
        let s = Primitive::Sphere {
            center: Vec3::new(0.0, 0.0, -1e4),
            radius: 1.0,
        };
        let t = s.intersect(&ray(Vec3::new(0.5, 0.0, 0.0), -Vec3::Z));
        let exact = 1e4 - (1.0f32 - 0.25).sqrt();
        assert!((t - exact).abs() < 2e-3, "{t} vs {exact}"); // 2 ulp of 1e4 is 2e-3
    }

    #[test]
    fn disk_hit_inside_its_radius() {
        let n = Vec3::new(0.0, 1.0, 1.0).normalize();
        let disk = Primitive::Disk {
            center: Vec3::new(1.0, 2.0, 3.0),
            normal: n,
            radius: 0.5,
        };
        let o = Vec3::new(1.0, 2.0, 3.0) + n * 2.0;
        assert!((disk.intersect(&ray(o, -n)) - 2.0).abs() < 1e-5);
        let (t, b) = n.any_orthonormal_pair();
        assert!(disk.intersect(&ray(o + t * 0.45, -n)).is_finite());
        assert_eq!(disk.intersect(&ray(o + b * 0.55, -n)), f32::INFINITY);
        // The box holds the rim.
        let placed = Placed {
            primitive: disk,
            shape: 0,
        };
        let aabb = placed.aabb();
        for k in 0..16 {
            let a = k as f32 * std::f32::consts::TAU / 16.0;
            let rim = Vec3A::from(Vec3::new(1.0, 2.0, 3.0) + (t * a.cos() + b * a.sin()) * 0.5);
            assert!(
                rim.cmpge(aabb.min).all() && rim.cmple(aabb.max).all(),
                "{rim}"
            );
        }
    }

    #[test]
    fn parallelogram_and_triangle_bounds() {
        let q = Primitive::parallelogram(Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!((q.intersect(&ray(Vec3::new(0.5, 0.5, 2.0), -Vec3::Z)) - 2.0).abs() < 1e-6);
        // The crossing's coordinates are (a, b) of corner + a·u + b·v, and the hit lies there.
        let o = Vec3::new(0.25, 0.75, 2.0);
        let crossing = q.crossing(&ray(o, -Vec3::Z));
        assert_eq!(crossing.coordinates, [0.25, 0.75]);
        let hit = q.local_hit(o, -Vec3::Z, crossing);
        assert_eq!(hit.position, Vec3::new(0.25, 0.75, 0.0));
        assert_eq!(
            q.intersect(&ray(Vec3::new(1.5, 0.5, 2.0), -Vec3::Z)),
            f32::INFINITY
        );
        let t = Primitive::Triangle {
            v0: Vec3::ZERO,
            e1: Vec3::X,
            e2: Vec3::Y,
            triangle: 0,
        };
        assert!((t.intersect(&ray(Vec3::new(0.25, 0.25, -1.0), Vec3::Z)) - 1.0).abs() < 1e-6);
        assert_eq!(
            t.intersect(&ray(Vec3::new(0.75, 0.75, -1.0), Vec3::Z)),
            f32::INFINITY
        );
        // At v0 + 0.2·e1 + 0.3·e2: barycentrics (0.5, 0.2, 0.3), from the crossing's.
        let o = Vec3::new(0.2, 0.3, -1.0);
        let crossing = t.crossing(&ray(o, Vec3::Z));
        let hit = t.local_hit(o, Vec3::Z, crossing);
        let expected = [0.5, 0.2, 0.3];
        for (got, want) in hit.barycentric.into_iter().zip(expected) {
            assert!((got - want).abs() < 1e-6, "{:?}", hit.barycentric);
        }
        assert!((hit.position - Vec3::new(0.2, 0.3, 0.0)).length() < 1e-6);
    }
}
