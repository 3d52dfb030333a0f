//! The triangles of a BVH leaf tested four at a time, one per vector lane (SSE2 on x86-64,
//! glam's scalar `Vec4` elsewhere), as Embree does with its triangle4 leaves.
//!
//! Each lane runs [`Primitive::intersect`]'s triangle test with the same operations in the same
//! order, so its answer is that test's bit for bit: lanes change how many triangles one
//! instruction tests, not what any test finds. A leaf that holds anything but triangles keeps
//! the primitive-by-primitive test.

use super::primitive::{Placed, Primitive};
use glam::{BVec4A, Vec3, Vec4};
use obvhs::{bvh2::Bvh2, ray::Ray};

/// Triangles per block: the lanes of a `Vec4`.
pub const LANES: usize = 4;

/// Up to four triangles, each as v0 and its two edges, coordinate by coordinate.
#[derive(Clone, Copy, Debug)]
pub struct TriangleBlock {
    v0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
}

/// The triangle blocks of every leaf that holds triangles only.
#[derive(Debug, Default)]
pub struct LeafLanes {
    blocks: Vec<TriangleBlock>,
    /// For a leaf's first primitive (BVH order), its first block, or `NONE`.
    first_block: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl LeafLanes {
    /// Blocks for the leaves of `bvh` over `primitives` (in BVH order) that are all triangles.
    pub fn build(bvh: &Bvh2, primitives: &[Placed]) -> Self {
        let mut lanes = LeafLanes {
            blocks: Vec::new(),
            first_block: vec![NONE; primitives.len()],
        };
        for node in bvh.nodes.iter().filter(|n| n.is_leaf() && n.prim_count > 0) {
            let first = node.first_index as usize;
            let leaf = &primitives[first..first + node.prim_count as usize];
            let triangles: Option<Vec<[Vec3; 3]>> = leaf
                .iter()
                .map(|p| match p.primitive {
                    Primitive::Triangle { v0, e1, e2, .. } => Some([v0, e1, e2]),
                    _ => None,
                })
                .collect();
            let Some(triangles) = triangles else {
                continue;
            };
            lanes.first_block[first] = lanes.blocks.len() as u32;
            lanes
                .blocks
                .extend(triangles.chunks(LANES).map(TriangleBlock::new));
        }
        lanes
    }

    /// The number of blocks.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.blocks.len()
    }

    /// The blocks of the leaf whose first primitive is `first`, if it was given lanes.
    #[inline]
    pub fn of_leaf(&self, first: u32, count: u32) -> Option<&[TriangleBlock]> {
        let start = *self.first_block.get(first as usize)?;
        if start == NONE {
            return None;
        }
        let start = start as usize;
        Some(&self.blocks[start..start + (count as usize).div_ceil(LANES)])
    }
}

/// A ray's origin and direction splatted across the lanes, made once per ray.
#[derive(Clone, Copy, Debug)]
pub struct LaneRay {
    o: [Vec4; 3],
    d: [Vec4; 3],
    tmin: Vec4,
}

impl LaneRay {
    /// `ray`'s origin and direction as the one-by-one test reads them.
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        LaneRay {
            o: Vec3::from(ray.origin).to_array().map(Vec4::splat),
            d: Vec3::from(ray.direction).to_array().map(Vec4::splat),
            tmin: Vec4::splat(ray.tmin),
        }
    }
}

impl TriangleBlock {
    fn new(triangles: &[[Vec3; 3]]) -> Self {
        // Lanes past the last triangle get a triangle with no area: its determinant is 0, so
        // it is never hit.
        let lane = |which: usize, axis: usize| {
            Vec4::from_array(std::array::from_fn(|i| {
                triangles.get(i).map_or(0.0, |t| t[which][axis])
            }))
        };
        TriangleBlock {
            v0: [lane(0, 0), lane(0, 1), lane(0, 2)],
            e1: [lane(1, 0), lane(1, 1), lane(1, 2)],
            e2: [lane(2, 0), lane(2, 1), lane(2, 2)],
        }
    }

    /// Each lane's ray parameter in (tmin, `tmax`), +∞ where its triangle is missed: lane i is
    /// `Primitive::intersect` of triangle i, bit for bit (the Möller–Trumbore test of
    /// `intersect_triangle`, operation for operation).
    #[inline]
    pub fn hits(&self, ray: &LaneRay, tmax: f32) -> [f32; LANES] {
        let TriangleBlock { v0, e1, e2 } = self;
        let (o, d) = (&ray.o, &ray.d);
        let p = cross(d, e2);
        let det = dot(e1, &p);
        let inv = Vec4::ONE / det;
        let s = [o[0] - v0[0], o[1] - v0[1], o[2] - v0[2]];
        let b1 = dot(&s, &p) * inv;
        let q = cross(&s, e1);
        let b2 = dot(d, &q) * inv;
        let t = dot(e2, &q) * inv;
        let facing = det.cmpne(Vec4::ZERO) & det.is_finite_mask();
        let inside = b1.cmpge(Vec4::ZERO)
            & b1.cmple(Vec4::ONE)
            & !(b2.cmplt(Vec4::ZERO) | (b1 + b2).cmpgt(Vec4::ONE));
        let within = t.cmpgt(ray.tmin) & t.cmplt(Vec4::splat(tmax));
        let hit: BVec4A = facing & inside & within;
        Vec4::select(hit, t, Vec4::INFINITY).to_array()
    }
}

/// glam's `Vec3::cross`, lane by lane.
#[inline(always)]
fn cross(a: &[Vec4; 3], b: &[Vec4; 3]) -> [Vec4; 3] {
    [
        a[1] * b[2] - b[1] * a[2],
        a[2] * b[0] - b[2] * a[0],
        a[0] * b[1] - b[0] * a[1],
    ]
}

/// glam's `Vec3::dot`, lane by lane.
#[inline(always)]
fn dot(a: &[Vec4; 3], b: &[Vec4; 3]) -> Vec4 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;

    fn ray(origin: Vec3, direction: Vec3, tmax: f32) -> Ray {
        Ray::new(Vec3A::from(origin), Vec3A::from(direction), 0.0, tmax)
    }

    fn triangle(v0: Vec3, e1: Vec3, e2: Vec3) -> Placed {
        let primitive = Primitive::Triangle {
            v0,
            e1,
            e2,
            triangle: 0,
        };
        Placed {
            primitive,
            shape: 0,
        }
    }

    /// Every lane against `Primitive::intersect` of its triangle, bit for bit; returns how
    /// many lanes were hit.
    fn check(triangles: &[Placed], ray: &Ray) -> usize {
        let corners: Vec<[Vec3; 3]> = triangles
            .iter()
            .map(|p| match p.primitive {
                Primitive::Triangle { v0, e1, e2, .. } => [v0, e1, e2],
                _ => unreachable!(),
            })
            .collect();
        let block = TriangleBlock::new(&corners);
        let lanes = block.hits(&LaneRay::new(ray), ray.tmax);
        for (i, lane) in lanes.iter().enumerate() {
            let expected = triangles
                .get(i)
                .map_or(f32::INFINITY, |t| t.primitive.intersect(ray));
            assert_eq!(lane.to_bits(), expected.to_bits(), "lane {i} of {ray:?}");
        }
        lanes.iter().filter(|t| t.is_finite()).count()
    }

    #[test]
    fn lanes_are_the_one_by_one_test_on_edges_and_corners() {
        // Integer triangles and rays along -z through a grid of quarter points: the
        // barycentrics are exact, so rays land exactly on edges (b1 = 0, b1 + b2 = 1) and
        // corners, where < and ≤ differ.
        let triangles = [
            triangle(Vec3::ZERO, Vec3::X, Vec3::Y),
            triangle(Vec3::new(1.0, 1.0, 0.0), -Vec3::X, -Vec3::Y),
            triangle(Vec3::new(0.0, 0.0, -1.0), Vec3::X * 2.0, Vec3::Y * 2.0),
            // No area: never hit.
            triangle(Vec3::ZERO, Vec3::X, Vec3::X * 2.0),
        ];
        let mut hits = 0;
        for i in -2..=10 {
            for j in -2..=10 {
                let origin = Vec3::new(i as f32 * 0.25, j as f32 * 0.25, 1.0);
                for tmax in [f32::INFINITY, 1.0, 1.5, 2.0] {
                    hits += check(&triangles, &ray(origin, -Vec3::Z, tmax));
                    // Parallel to the triangles' plane.
                    hits += check(&triangles, &ray(origin, Vec3::X, tmax));
                }
            }
        }
        assert!(hits > 100, "{hits}");
    }

    #[test]
    fn lanes_are_the_one_by_one_test_on_random_rays() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        let point = |next: &mut dyn FnMut() -> f32| Vec3::new(next(), next(), next());
        let (mut hits, mut partial) = (0, 0);
        for n in 0..4000 {
            // 1 to 4 triangles: partly filled blocks too.
            let count = n % 4 + 1;
            let triangles: Vec<Placed> = (0..count)
                .map(|_| triangle(point(&mut next), point(&mut next), point(&mut next)))
                .collect();
            // Aimed at a point of one triangle's parallelogram: inside it about half the time.
            let Primitive::Triangle { v0, e1, e2, .. } = triangles[n % count].primitive else {
                unreachable!()
            };
            let (a, b) = (next().abs(), next().abs());
            let origin = point(&mut next) * 3.0;
            let direction = (v0 + e1 * a + e2 * b - origin).normalize_or(Vec3::X);
            let tmax = if n % 3 == 0 { 2.5 } else { f32::INFINITY };
            let h = check(&triangles, &ray(origin, direction, tmax));
            hits += h;
            partial += (h > 0 && count < LANES) as usize;
        }
        assert!(hits > 1000 && partial > 500, "{hits} {partial}");
    }
}
