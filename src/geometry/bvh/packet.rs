//! Shadow rays that leave one point, traced together: a packet of up to [`PACKET`] rays walks
//! the BVH once, and each node's box is tested for all of its rays in one pass over lanes
//! (which the compiler turns into vector instructions), instead of one walk per ray.
//!
//! The answer is [`SceneGeometry::unoccluded`]'s for every ray, bit for bit: a lane's box test
//! is obvhs' `Aabb::intersect_ray` on that ray's own `Ray` (the same products, and `min`/`max`
//! in the SSE order, `a < b ? a : b`), a lane enters a node only where it entered the parent
//! and meets the node's box, and its primitives are tested by the same
//! [`Primitive::intersect`](super::Primitive::intersect). A ray is blocked where some leaf it
//! reaches holds a primitive it meets short of its length, whatever the order of the walk, so
//! the packet's order (and its early exit once every lane is blocked) cannot change the result.

use super::{make_ray, SceneGeometry, TRAVERSAL_STACK};
use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use std::mem::MaybeUninit;

/// The most rays in one packet.
pub const PACKET: usize = 8;

/// The fewest rays worth a packet: for fewer, setting up the lanes costs more than the walks
/// it saves (measured: two rays in a packet made a two-light scene's render 1.4× slower).
pub const FEWEST_IN_PACKET: usize = 3;

/// One shadow ray of a packet: a unit direction and the length to test.
#[derive(Clone, Copy, Debug)]
pub struct ShadowRay {
    pub direction: Vec3,
    pub distance: f32,
}

/// A packet's rays in lanes: the inverse direction per axis and the length.
struct Lanes {
    inverse: [[f32; PACKET]; 3],
    length: [f32; PACKET],
}

impl SceneGeometry {
    /// Whether each of `rays`, all from `origin`, is unoccluded, as bit i for ray i: what
    /// [`unoccluded`](Self::unoccluded) says for each, from one walk of the BVH. At most
    /// [`PACKET`] rays.
    pub fn unoccluded_packet(&self, origin: Vec3, rays: &[ShadowRay]) -> u32 {
        assert!(rays.len() <= PACKET, "a packet holds at most {PACKET} rays");
        let all = (1u32 << rays.len()) - 1;
        let bvh = match &self.bvh {
            Some(bvh) if self.shallow && rays.len() >= FEWEST_IN_PACKET => bvh,
            // No tree, one deeper than the stack, or too few rays: ray by ray.
            _ => {
                return rays.iter().enumerate().fold(0, |visible, (i, ray)| {
                    let free = self.unoccluded(origin, ray.direction, ray.distance);
                    visible | (u32::from(free) << i)
                })
            }
        };
        // Lanes past the rays repeat the first (their answers are masked off).
        let first = make_ray(origin, rays[0].direction, rays[0].distance);
        let mut obvhs_rays = [first; PACKET];
        for (lane, ray) in obvhs_rays.iter_mut().zip(rays).skip(1) {
            *lane = make_ray(origin, ray.direction, ray.distance);
        }
        let lanes = Lanes {
            inverse: std::array::from_fn(|axis| {
                std::array::from_fn(|i| obvhs_rays[i].inv_direction[axis])
            }),
            length: std::array::from_fn(|i| obvhs_rays[i].tmax),
        };
        let origin = Vec3A::from(origin);
        // Lanes past the rays count as blocked from the start.
        let mut blocked = !all;
        // Left uninitialised, as `TraversalStack` is: only what was pushed is read.
        let mut stack = [const { MaybeUninit::<(u32, u32)>::uninit() }; TRAVERSAL_STACK];
        let mut pending = 0;
        let root = entered(&bvh.nodes[0].aabb, origin, &lanes) & all;
        if root != 0 {
            stack[0] = MaybeUninit::new((0, root));
            pending = 1;
        }
        while pending > 0 {
            pending -= 1;
            // SAFETY: every slot below `pending` was written before `pending` passed it.
            let (index, entering) = unsafe { stack[pending].assume_init() };
            let entering = entering & !blocked;
            if entering == 0 {
                continue;
            }
            let node = &bvh.nodes[index as usize];
            if node.is_leaf() {
                for id in node.first_index..node.first_index + node.prim_count {
                    let primitive = &self.primitives[id as usize].primitive;
                    let mut open = entering & !blocked;
                    while open != 0 {
                        let lane = open.trailing_zeros() as usize;
                        open &= open - 1;
                        let ray = &obvhs_rays[lane];
                        if primitive.intersect(ray) < ray.tmax {
                            blocked |= 1 << lane;
                        }
                    }
                }
                if blocked == u32::MAX {
                    return 0;
                }
            } else {
                for child in [node.first_index + 1, node.first_index] {
                    let lanes_in = entered(&bvh.nodes[child as usize].aabb, origin, &lanes);
                    let lanes_in = lanes_in & entering;
                    if lanes_in != 0 {
                        // The tree's depth was checked against the capacity: the index is
                        // checked anyway (a panic, never a lost node).
                        stack[pending] = MaybeUninit::new((child, lanes_in));
                        pending += 1;
                    }
                }
            }
        }
        !blocked & all
    }
}

/// The lanes whose rays meet `aabb` short of their length: obvhs' `Aabb::intersect_ray` per
/// lane, `(bound − origin) · inverse` per axis, the near and far distances by SSE `min`/`max`
/// (`a < b ? a : b`, `a > b ? a : b`) in glam's order, a hit where far ≥ near and far ≥ 0.
#[inline(always)]
fn entered(aabb: &Aabb, origin: Vec3A, lanes: &Lanes) -> u32 {
    let low = (aabb.min - origin).to_array();
    let high = (aabb.max - origin).to_array();
    let min = |a: f32, b: f32| if a < b { a } else { b };
    let max = |a: f32, b: f32| if a > b { a } else { b };
    let mut near = [[0.0f32; PACKET]; 3];
    let mut far = [[0.0f32; PACKET]; 3];
    for axis in 0..3 {
        for i in 0..PACKET {
            let t1 = low[axis] * lanes.inverse[axis][i];
            let t2 = high[axis] * lanes.inverse[axis][i];
            near[axis][i] = min(t1, t2);
            far[axis][i] = max(t1, t2);
        }
    }
    let mut mask = 0u32;
    for i in 0..PACKET {
        let t_near = max(max(near[0][i], near[1][i]), near[2][i]);
        let t_far = min(min(far[0][i], far[1][i]), far[2][i]);
        let t = if t_far >= t_near && t_far >= 0.0 {
            t_near
        } else {
            f32::INFINITY
        };
        mask |= u32::from(t < lanes.length[i]) << i;
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Shape, ShapeGeometry};

    /// Packets of 1 to 8 rays from random origins, random and axis-aligned directions (with
    /// `-0.0` components), finite and infinite lengths, answer as `unoccluded` does ray by
    /// ray, through our traversal and through the fallback a deep tree takes.
    #[test]
    fn a_packet_answers_as_its_rays_one_by_one() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut shapes = vec![Shape {
            material: 0,
            geometry: ShapeGeometry::Quad {
                corner: Vec3::new(-4.0, -1.0, 4.0),
                u: Vec3::new(8.0, 0.0, 0.0),
                v: Vec3::new(0.0, 0.0, -8.0),
            },
        }];
        for i in 0..200 {
            let at = Vec3::new(next() * 8.0 - 4.0, next() * 3.0 - 1.0, next() * 8.0 - 4.0);
            let geometry = if i % 4 == 0 {
                let (u, v) = (
                    Vec3::new(next(), 0.0, next()),
                    Vec3::new(0.0, next(), next()),
                );
                ShapeGeometry::Quad { corner: at, u, v }
            } else {
                let radius = 0.02 + 0.25 * next();
                ShapeGeometry::Sphere { center: at, radius }
            };
            shapes.push(Shape {
                material: 0,
                geometry,
            });
        }
        let ours = SceneGeometry::build(&shapes);
        let mut deep = SceneGeometry::build(&shapes);
        deep.shallow = false;
        assert!(ours.shallow);
        let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
        let (mut mixed, mut all_blocked, mut all_free) = (0, 0, 0);
        for packet in 0..3000 {
            let origin = Vec3::new(next() * 10.0 - 5.0, next() * 5.0 - 1.0, next() * 10.0 - 5.0);
            let n = 1 + packet % PACKET;
            let rays: Vec<ShadowRay> = (0..n)
                .map(|i| {
                    let direction = if (packet + i) % 7 == 0 {
                        axes[(packet + i) % 6]
                    } else {
                        Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize()
                    };
                    let distance = if (packet + i) % 3 == 0 {
                        f32::INFINITY
                    } else {
                        next() * 6.0
                    };
                    ShadowRay {
                        direction,
                        distance,
                    }
                })
                .collect();
            let one_by_one = rays.iter().enumerate().fold(0u32, |m, (i, r)| {
                m | u32::from(ours.unoccluded(origin, r.direction, r.distance)) << i
            });
            assert_eq!(
                ours.unoccluded_packet(origin, &rays),
                one_by_one,
                "{packet}"
            );
            assert_eq!(
                deep.unoccluded_packet(origin, &rays),
                one_by_one,
                "{packet}"
            );
            let full = (1u32 << n) - 1;
            match one_by_one {
                0 => all_blocked += 1,
                m if m == full => all_free += 1,
                _ => mixed += 1,
            }
        }
        // Every kind of outcome occurs often enough to matter (the early exit once all lanes
        // are blocked, and packets whose lanes part ways).
        assert!(
            mixed > 1000 && all_blocked > 100 && all_free > 100,
            "{mixed} {all_blocked} {all_free}"
        );
    }

    #[test]
    fn an_empty_scene_blocks_nothing() {
        let empty = SceneGeometry::build(&[]);
        let ray = ShadowRay {
            direction: Vec3::Y,
            distance: 1.0,
        };
        assert_eq!(empty.unoccluded_packet(Vec3::ZERO, &[ray; 5]), 0b11111);
        assert_eq!(empty.unoccluded_packet(Vec3::ZERO, &[]), 0);
    }
}
