//! A four-wide BVH collapsed from obvhs' `Bvh2`, whose node tests a ray against its four
//! children's boxes in one pass of vector operations.
//!
//! obvhs builds the tree (its SAH builder is good and ours to reuse); the traversal is ours.
//! A `Bvh2` walk tests two boxes per node, each with three-component vectors reduced across
//! their lanes. Here a node stores its children's bounds axis by axis (the four lower bounds on
//! an axis in one vector, the four upper ones in another), so the four slab tests are twelve
//! lane-wise subtractions and multiplications, and the tree is about half as deep.
//!
//! Each box test is obvhs' `Aabb::intersect_ray` lane by lane, with the same operations in the
//! same order: `(bound − origin) · inv_direction` per slab, nearest exit against furthest
//! entry. The near bound of an axis is picked by the sign of the ray's direction instead of
//! by a `min` of the two slab distances; for a positive inverse `(lo − o)·inv ≤ (hi − o)·inv`
//! (rounding is monotonic), so the value is the one `min` would pick. An empty slot has the box
//! lo = +∞, hi = −∞, which no ray meets.

use super::primitive::{Crossing, Placed, PrimitiveHit};
use super::ray_lanes::{crossings, RayLanes};
use glam::{BVec4A, Vec3, Vec3A, Vec4};
use obvhs::bvh2::Bvh2;
use obvhs::ray::Ray;
use std::mem::MaybeUninit;

/// Four children of a node: their boxes, axis by axis, and what each child is.
#[derive(Clone, Copy, Debug)]
struct Node {
    /// `bounds[a]` the four lower bounds on axis a, `bounds[3 + a]` the upper ones.
    bounds: [Vec4; 6],
    /// An inner child's node index, or a leaf's first primitive.
    child: [u32; 4],
    /// A leaf's primitive count; 0 for an inner child (and for an empty slot).
    count: [u32; 4],
}

/// A child still to visit: what it is, as [`Node`] holds it, and where the ray enters its box.
#[derive(Clone, Copy)]
struct Entry {
    child: u32,
    count: u32,
    near: f32,
}

/// A child still to visit in a packet's walk, the rays (bit i for ray i) that go into it, and
/// the nearest entry into its box among them.
#[derive(Clone, Copy)]
struct PacketEntry {
    child: u32,
    count: u32,
    rays: u32,
    near: f32,
}

/// Notes in `best` the first of the `count` primitives from `first` that `ray` meets before its
/// `tmax` (the nearest; of equals, the first), and shortens the ray to it.
#[inline(always)]
fn closest_in_leaf(
    primitives: &[Placed],
    (first, count): (u32, u32),
    ray: &mut Ray,
    best: &mut Option<PrimitiveHit>,
) {
    for id in first..first + count {
        let crossing = primitives[id as usize].primitive.crossing(ray);
        if crossing.t < ray.tmax {
            (*best, ray.tmax) = (Some(PrimitiveHit { id, crossing }), crossing.t);
        }
    }
}

/// [`closest_in_leaf`] for each ray of a packet whose bit is set in `active`, four rays at a
/// time ([`crossings`]): for each ray the same primitives in the same order, against the same
/// `tmax`, so the same hit bit for bit. `quads` are the rays in lanes, from one origin,
/// starting at `tmin`; `tmax` each ray's, shortened by its hits.
#[inline(always)]
fn closest_in_leaf_packet<const N: usize>(
    primitives: &[Placed],
    (first, count): (u32, u32),
    (quads, tmin, active): (&[RayLanes; 2], f32, u32),
    tmax: &mut [f32; 8],
    best: &mut [Option<PrimitiveHit>; N],
) {
    for id in first..first + count {
        let primitive = &primitives[id as usize].primitive;
        for (q, quad) in quads.iter().enumerate() {
            let mask = (active >> (4 * q)) & 0b1111;
            if mask == 0 {
                continue;
            }
            let (t, [a, b]) = crossings(primitive, quad, tmin);
            let far = Vec4::from_slice(&tmax[4 * q..4 * q + 4]);
            let hit = t.cmpgt(Vec4::splat(tmin)) & t.cmplt(far);
            for lane in lanes(hit.bitmask() & mask) {
                let i = 4 * q + lane;
                let crossing = Crossing {
                    t: t[lane],
                    coordinates: [a[lane], b[lane]],
                };
                (best[i], tmax[i]) = (Some(PrimitiveHit { id, crossing }), t[lane]);
            }
        }
    }
}

/// The lanes set in `hits`, the farthest by `near` first (of equals, the lower lane first),
/// and how many: pushed in this order, the nearest child is popped first.
#[inline(always)]
fn far_to_near(hits: u32, near: &[f32; 4]) -> ([usize; 4], usize) {
    let mut order = [0usize; 4];
    let mut n = 0;
    for lane in lanes(hits) {
        let mut k = n;
        while k > 0 && near[order[k - 1]] < near[lane] {
            order[k] = order[k - 1];
            k -= 1;
        }
        order[k] = lane;
        n += 1;
    }
    (order, n)
}

/// Bits 0–3 of `mask` moved to bits 0, 8, 16 and 24 (the product adds `mask` shifted by 0, 7,
/// 14 and 21; each kept bit receives one of them alone).
#[inline(always)]
fn spread(mask: u32) -> u32 {
    (mask & 0b1111).wrapping_mul(0x0020_4081) & 0x0101_0101
}

/// The children met by any ray, bit k for child k, of `met` that holds child k's rays in its
/// byte k: each byte folded onto its lowest bit, and those four bits gathered (the product
/// adds the bits at 0, 8, 16 and 24 shifted to 24, 25, 26 and 27, with no carries).
#[inline(always)]
fn children_met(met: u32) -> u32 {
    let mut folded = met | (met >> 4);
    folded |= folded >> 2;
    folded |= folded >> 1;
    ((folded & 0x0101_0101).wrapping_mul(0x0102_0408) >> 24) & 0b1111
}

/// The set bits of `mask`, lowest first.
#[inline(always)]
fn lanes(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let lane = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            lane
        })
    })
}

/// The four-wide tree. The primitives it indexes are the caller's, in `Bvh2` order.
#[derive(Debug)]
pub struct Bvh4 {
    nodes: Vec<Node>,
    /// Whether a traversal fits [`ArrayStack`] (else it takes a growing one).
    shallow: bool,
    /// Whether a point's shadow rays walk the tree together ([`Bvh4::unoccluded_packet`]):
    /// not deeper than [`SHADOW_PACKET_DEPTH`].
    shadow_packets: bool,
}

/// The deepest tree whose shadow rays from one point walk it together. Deeper, the rays to
/// different lights part ways near the root and the shared walk costs more than it saves:
/// 16 lights over a grid mesh, instructions per sample of the packet walk against the rays
/// walked one by one, were 8224 / 8653 at depth 4 (128 triangles), 10661 / 10526 at depth 6
/// (1152), 12794 / 11830 at depth 8 (10368) and 16411 / 14432 at depth 10 (100,352).
const SHADOW_PACKET_DEPTH: usize = 4;

/// The entries [`ArrayStack`] holds. A node pushes at most four entries after popping one, so
/// a tree of depth d never holds more than 3·d + 1.
const ARRAY_STACK: usize = 96;

impl Bvh4 {
    /// Collapses `bvh`: each node takes its children's places by their own children, the
    /// child of largest surface area first, until it has four or only leaves.
    pub fn collapse(bvh: &Bvh2) -> Self {
        let mut nodes = vec![empty_node()];
        let root = &bvh.nodes[0];
        // A node's slots: the Bvh2 nodes that will be its (up to four) children.
        let pair = |first: u32| ([first as usize, first as usize + 1, 0, 0], 2);
        let first = if root.is_leaf() {
            ([0; 4], 1)
        } else {
            pair(root.first_index)
        };
        let mut pending = vec![(0usize, first)];
        while let Some((index, (mut slots, mut len))) = pending.pop() {
            while len < 4 {
                let widest = slots[..len]
                    .iter()
                    .enumerate()
                    .filter(|(_, &s)| !bvh.nodes[s].is_leaf())
                    .max_by(|(_, &a), (_, &b)| {
                        let area = |s: usize| bvh.nodes[s].aabb.half_area();
                        area(a).total_cmp(&area(b))
                    })
                    .map(|(k, _)| k);
                let Some(k) = widest else { break };
                let first = bvh.nodes[slots[k]].first_index as usize;
                slots[k] = first;
                slots[len] = first + 1;
                len += 1;
            }
            let mut node = empty_node();
            for (lane, &s) in slots[..len].iter().enumerate() {
                let source = &bvh.nodes[s];
                let (lo, hi) = (source.aabb.min.to_array(), source.aabb.max.to_array());
                for a in 0..3 {
                    node.bounds[a][lane] = lo[a];
                    node.bounds[3 + a][lane] = hi[a];
                }
                if source.is_leaf() {
                    node.child[lane] = source.first_index;
                    node.count[lane] = source.prim_count;
                } else {
                    node.child[lane] = nodes.len() as u32;
                    nodes.push(empty_node());
                    pending.push((node.child[lane] as usize, pair(source.first_index)));
                }
            }
            nodes[index] = node;
        }
        let depth = depth(&nodes);
        Bvh4 {
            nodes,
            shallow: 3 * depth < ARRAY_STACK,
            shadow_packets: depth <= SHADOW_PACKET_DEPTH,
        }
    }

    /// The primitive a ray meets first before `ray.tmax`, and the ray parameter there; of
    /// hits at exactly the same distance, the first one found.
    #[inline]
    pub fn closest(&self, primitives: &[Placed], ray: Ray) -> Option<PrimitiveHit> {
        if self.shallow {
            self.closest_with(primitives, ray, &mut ArrayStack::new())
        } else {
            self.closest_with(primitives, ray, &mut Vec::new())
        }
    }

    /// Whether no primitive meets the ray before `ray.tmax`.
    #[inline]
    pub fn unoccluded(&self, primitives: &[Placed], ray: Ray) -> bool {
        if self.shallow {
            self.unoccluded_with(primitives, ray, &mut ArrayStack::new())
        } else {
            self.unoccluded_with(primitives, ray, &mut Vec::new())
        }
    }

    /// [`closest`](Self::closest) for each of up to 8 rays whose bit is set in `active`
    /// (`None` for the others), walking the tree once for all. The rays must share their
    /// origin and `tmin` (a pixel's camera rays): a node's bounds less the origin are formed
    /// once, and a leaf tests its primitives against four rays at a time ([`crossings`]).
    /// The same ray parameters bit for bit; of hits at exactly the same distance, the first
    /// one this walk finds (which may be another than `closest` finds).
    ///
    /// Where the rays' directions agree in sign on every axis (a pixel's rays nearly always
    /// do), a node's boxes are tested once for the packet, against the bounds of its inverse
    /// directions ([`Frustum`]); a ray then tests the primitives of every leaf the packet
    /// enters, which holds every leaf its own walk would enter. Elsewhere each ray is tested
    /// against the boxes, and a node is visited for the rays that met its box.
    pub fn closest_packet<const N: usize>(
        &self,
        primitives: &[Placed],
        rays: [Ray; N],
        active: u32,
    ) -> [Option<PrimitiveHit>; N] {
        const { assert!(N <= 8, "at most 8 rays in a packet") };
        let active = active & ((1 << N) - 1);
        if !self.shallow {
            return std::array::from_fn(|i| {
                let traced = active & (1 << i) != 0;
                traced.then(|| self.closest(primitives, rays[i])).flatten()
            });
        }
        let (origin, tmin) = (Vec3::from(rays[0].origin), rays[0].tmin);
        debug_assert!(rays
            .iter()
            .all(|r| Vec3::from(r.origin) == origin && r.tmin == tmin));
        let walk = PacketWalk::new(&rays, active, origin);
        match Frustum::new(&rays, active) {
            // Every ray goes into each child the packet meets, and the packet ends where the
            // farthest of them does (an inactive ray's end is −∞).
            Some(frustum) => {
                self.walk_packet(primitives, walk, farthest, |offsets, reaching, _, far| {
                    let (near, hit) = frustum.test_offsets(offsets, far);
                    let met = hit.bitmask();
                    (
                        [0, 1, 2, 3].map(|lane| reaching * ((met >> lane) & 1)),
                        near,
                    )
                })
            }
            None => {
                let slabs = rays.each_ref().map(Slabs::new);
                self.walk_packet(
                    primitives,
                    walk,
                    |_| f32::INFINITY,
                    |offsets, reaching, tmax, _| {
                        // For each child, the rays that meet its box and the nearest entry
                        // among them. `met` holds child k's rays in its byte k (bit i: ray i),
                        // so that a ray's four answers are added at once; a lane's nearest
                        // entry is kept where its box was met (an entry there is never NaN, so
                        // the vector minimum is `f32::min`).
                        let (mut met, mut nearest) = (0u32, Vec4::INFINITY);
                        for i in lanes(reaching) {
                            let (near, hit) = slabs[i].test_offsets(offsets, tmax[i]);
                            nearest = Vec4::select(hit, nearest.min(near), nearest);
                            met |= spread(hit.bitmask()) << i;
                        }
                        ([0, 1, 2, 3].map(|lane| (met >> (8 * lane)) & 0xff), nearest)
                    },
                )
            }
        }
    }

    /// Whether a point's shadow rays pay for walking the tree together
    /// ([`unoccluded_packet`](Self::unoccluded_packet)): in a tree at most
    /// [`SHADOW_PACKET_DEPTH`] levels deep.
    pub fn walks_shadow_packets(&self) -> bool {
        self.shadow_packets
    }

    /// Whether each of up to 8 rays whose bit is set in `active` is unoccluded
    /// ([`unoccluded`](Self::unoccluded)), as bit i for ray i (0 for the others), walking the
    /// tree once for all (in a tree too deep for [`ArrayStack`], one by one). The rays must
    /// share their origin and `tmin` (a shading point's shadow rays): a node's bounds
    /// less the origin are formed once, and each ray is tested against its boxes. A node is
    /// visited for the rays that met its box and are not yet blocked, and a leaf tests its
    /// primitives for each of them, so a ray is blocked exactly where its own walk finds a
    /// blocker (in whatever order: any will do).
    pub fn unoccluded_packet<const N: usize>(
        &self,
        primitives: &[Placed],
        rays: [Ray; N],
        active: u32,
    ) -> u32 {
        const { assert!(N <= 8, "at most 8 rays in a packet") };
        let active = active & ((1 << N) - 1);
        if !self.shallow {
            return lanes(active).fold(0, |visible, i| {
                visible | (u32::from(self.unoccluded(primitives, rays[i])) << i)
            });
        }
        let origin = Vec3::from(rays[0].origin).to_array().map(Vec4::splat);
        debug_assert!(rays
            .iter()
            .all(|r| r.origin == rays[0].origin && r.tmin == rays[0].tmin));
        let mut visible = active;
        // Inner children still to visit, and the rays that met each.
        let mut stack = ArrayStack::<(u32, u32)>::new();
        let mut node = 0;
        let mut reaching = active;
        loop {
            let node_ref = &self.nodes[node as usize];
            let offsets = offsets(node_ref, &origin);
            // In byte k the rays that met child k (as in `closest_packet`).
            let mut met = 0u32;
            for i in lanes(reaching) {
                // Formed where it is used: most shadow rays meet no box below the root.
                let (_, hit) = Slabs::new(&rays[i]).test_offsets(&offsets, rays[i].tmax);
                met |= spread(hit.bitmask()) << i;
            }
            // A leaf is tested at once; the first inner child met is visited next, the others
            // wait on the stack.
            let mut next = None;
            for lane in lanes(children_met(met)) {
                let met = (met >> (8 * lane)) & 0xff;
                let (child, count) = (node_ref.child[lane], node_ref.count[lane]);
                if count > 0 {
                    for id in child..child + count {
                        let primitive = &primitives[id as usize].primitive;
                        for i in lanes(met & visible) {
                            if primitive.blocks(&rays[i]) {
                                visible &= !(1 << i);
                            }
                        }
                    }
                } else if next.is_none() {
                    next = Some((child, met));
                } else {
                    stack.push((child, met));
                }
            }
            // A ray blocked since its node was met goes no further.
            let next = next
                .filter(|&(_, rays)| rays & visible != 0)
                .or_else(|| loop {
                    let (child, rays) = stack.pop()?;
                    if rays & visible != 0 {
                        break Some((child, rays));
                    }
                });
            match next {
                Some((n, rays)) => (node, reaching) = (n, rays & visible),
                None => return visible,
            }
        }
    }

    /// The walk of [`closest_packet`](Self::closest_packet), with `children` the node test:
    /// given a node's bounds less the origin, the rays that reached it and their `tmax`, the
    /// rays that go on into each child (none: not met) and the nearest entry into each.
    #[inline(always)]
    fn walk_packet<const N: usize>(
        &self,
        primitives: &[Placed],
        mut walk: PacketWalk<N>,
        far: impl Fn(&[f32; 8]) -> f32,
        children: impl Fn(&[Vec4; 6], u32, &[f32; 8], f32) -> ([u32; 4], Vec4),
    ) -> [Option<PrimitiveHit>; N] {
        let mut stack = ArrayStack::<PacketEntry>::new();
        stack.push(PacketEntry {
            child: 0,
            count: 0,
            rays: walk.active,
            near: f32::NEG_INFINITY,
        });
        while let Some(entry) = stack.pop() {
            let far = far(&walk.tmax);
            if entry.near >= far {
                continue;
            }
            if entry.count > 0 {
                let leaf = (entry.child, entry.count);
                let packet = (&walk.quads, walk.tmin, entry.rays);
                closest_in_leaf_packet(primitives, leaf, packet, &mut walk.tmax, &mut walk.best);
                continue;
            }
            let node = &self.nodes[entry.child as usize];
            let offsets = offsets(node, &walk.origin);
            let (met, nearest) = children(&offsets, entry.rays, &walk.tmax, far);
            let nearest = nearest.to_array();
            let met_any = (0..4).fold(0, |m, lane| m | (u32::from(met[lane] != 0) << lane));
            let (order, n) = far_to_near(met_any, &nearest);
            for &lane in &order[..n] {
                stack.push(PacketEntry {
                    child: node.child[lane],
                    count: node.count[lane],
                    rays: met[lane],
                    near: nearest[lane],
                });
            }
        }
        walk.best
    }

    #[inline(always)]
    fn closest_with(
        &self,
        primitives: &[Placed],
        mut ray: Ray,
        stack: &mut impl Stack<Entry>,
    ) -> Option<PrimitiveHit> {
        let slabs = Slabs::new(&ray);
        let mut best = None;
        stack.push(root());
        while let Some(entry) = stack.pop() {
            if entry.near >= ray.tmax {
                continue;
            }
            if entry.count > 0 {
                closest_in_leaf(primitives, (entry.child, entry.count), &mut ray, &mut best);
                continue;
            }
            let node = &self.nodes[entry.child as usize];
            let (near, hits) = slabs.test(node, ray.tmax);
            let near = near.to_array();
            let (order, n) = far_to_near(hits, &near);
            for &lane in &order[..n] {
                stack.push(Entry {
                    child: node.child[lane],
                    count: node.count[lane],
                    near: near[lane],
                });
            }
        }
        best
    }

    #[inline(always)]
    fn unoccluded_with(
        &self,
        primitives: &[Placed],
        ray: Ray,
        stack: &mut impl Stack<u32>,
    ) -> bool {
        let slabs = Slabs::new(&ray);
        let mut node = 0;
        loop {
            let node_ref = &self.nodes[node as usize];
            let (_, hits) = slabs.test(node_ref, ray.tmax);
            // A leaf is tested at once; the first inner child met is visited next, the others
            // wait on the stack (in no order: any blocker will do).
            let mut next = None;
            for lane in lanes(hits) {
                let (child, count) = (node_ref.child[lane], node_ref.count[lane]);
                if count > 0 {
                    let mut ids = child..child + count;
                    if ids.any(|id| primitives[id as usize].primitive.blocks(&ray)) {
                        return false;
                    }
                } else if next.is_none() {
                    next = Some(child);
                } else {
                    stack.push(child);
                }
            }
            match next.or_else(|| stack.pop()) {
                Some(n) => node = n,
                None => return true,
            }
        }
    }
}

/// The root, as an entry: node 0, entered anywhere.
fn root() -> Entry {
    Entry {
        child: 0,
        count: 0,
        near: f32::NEG_INFINITY,
    }
}

fn empty_node() -> Node {
    let lo = Vec4::splat(f32::INFINITY);
    let hi = Vec4::splat(f32::NEG_INFINITY);
    Node {
        bounds: [lo, lo, lo, hi, hi, hi],
        child: [0; 4],
        count: [0; 4],
    }
}

/// The most nodes on a path from the root to a leaf's parent.
fn depth(nodes: &[Node]) -> usize {
    let mut deepest = 0;
    let mut pending = vec![(0usize, 1usize)];
    while let Some((index, d)) = pending.pop() {
        deepest = deepest.max(d);
        let node = &nodes[index];
        for lane in 0..4 {
            // An inner child has no primitives and a box (an empty slot has neither).
            if node.count[lane] == 0 && node.bounds[0][lane] <= node.bounds[3][lane] {
                pending.push((node.child[lane] as usize, d + 1));
            }
        }
    }
    deepest
}

/// A ray's origin and inverse direction in all four lanes, and which bound of each axis it
/// meets first.
struct Slabs {
    origin: [Vec4; 3],
    inv_direction: [Vec4; 3],
    /// Whether the ray runs towards −∞ on each axis (then it meets the upper bound first).
    negative: [bool; 3],
}

impl Slabs {
    #[inline(always)]
    fn new(ray: &Ray) -> Self {
        let (o, inv) = (ray.origin.to_array(), ray.inv_direction.to_array());
        Slabs {
            origin: o.map(Vec4::splat),
            inv_direction: inv.map(Vec4::splat),
            negative: negative_axes(ray.inv_direction),
        }
    }

    /// Where the ray enters each child's box, and a bit per child whose box it meets before
    /// `tmax` (obvhs' test: exit ≥ entry, exit ≥ 0, entry < tmax).
    #[inline(always)]
    fn test(&self, node: &Node, tmax: f32) -> (Vec4, u32) {
        let (entry, hit) = self.test_lanes(node, tmax);
        (entry, hit.bitmask())
    }

    /// [`test`](Self::test) with the children met as a lane mask.
    #[inline(always)]
    fn test_lanes(&self, node: &Node, tmax: f32) -> (Vec4, BVec4A) {
        self.test_offsets(&offsets(node, &self.origin), tmax)
    }

    /// [`test_lanes`](Self::test_lanes) of a node whose bounds less the ray's origin are
    /// `offsets` (rays from one origin share them).
    #[inline(always)]
    fn test_offsets(&self, offsets: &[Vec4; 6], tmax: f32) -> (Vec4, BVec4A) {
        // Written as a choice between two constants, so that the index needs no bounds check.
        let slab = |a: usize, upper: bool| {
            let offset = if upper { offsets[3 + a] } else { offsets[a] };
            offset * self.inv_direction[a]
        };
        slab_test(self.negative, (slab, slab), tmax)
    }
}

/// The slab test of four boxes, given each axis's distance to its near bound (`entering`) and
/// to its far one (`leaving`) as functions of the axis and of whether the bound is the upper
/// one: the entry is the greatest near distance, the exit the least far one, and a box is met
/// where exit ≥ entry, exit ≥ 0 and entry < `tmax` (obvhs' test). `negative` says per axis
/// whether the ray runs towards −∞ (then its near bound is the upper one).
#[inline(always)]
fn slab_test(
    negative: [bool; 3],
    (entering, leaving): (impl Fn(usize, bool) -> Vec4, impl Fn(usize, bool) -> Vec4),
    tmax: f32,
) -> (Vec4, BVec4A) {
    let [x, y, z] = negative;
    let entry = entering(0, x).max(entering(1, y)).max(entering(2, z));
    let exit = leaving(0, !x).min(leaving(1, !y)).min(leaving(2, !z));
    let hit = exit.cmpge(entry) & exit.cmpge(Vec4::ZERO) & entry.cmplt(Vec4::splat(tmax));
    (entry, hit)
}

/// Whether an inverse direction runs towards −∞ on each axis.
#[inline(always)]
fn negative_axes(inv_direction: Vec3A) -> [bool; 3] {
    let negative = inv_direction.cmplt(Vec3A::ZERO).bitmask();
    [0, 1, 2].map(|a| (negative >> a) & 1 == 1)
}

/// The farthest end among a packet's rays.
#[inline(always)]
fn farthest(tmax: &[f32; 8]) -> f32 {
    Vec4::from_slice(&tmax[..4])
        .max(Vec4::from_slice(&tmax[4..]))
        .max_element()
}

/// A packet's walk as it goes: the rays four by four in lanes (for the leaves), each ray's
/// `tmax` shortened by its hits, and the hits.
struct PacketWalk<const N: usize> {
    quads: [RayLanes; 2],
    tmin: f32,
    /// Eight in a row (a leaf loads four at once); −∞ for a ray not traced.
    tmax: [f32; 8],
    best: [Option<PrimitiveHit>; N],
    active: u32,
    /// The rays' common origin in every lane.
    origin: [Vec4; 3],
}

impl<const N: usize> PacketWalk<N> {
    #[inline(always)]
    fn new(rays: &[Ray; N], active: u32, origin: Vec3) -> Self {
        // A partial four repeats ray 0 (never read: its lanes are not in any mask).
        let quads = std::array::from_fn(|q| {
            let direction = |lane: usize| {
                let i = 4 * q + lane;
                Vec3::from(rays[if i < N { i } else { 0 }].direction)
            };
            RayLanes::new(origin, std::array::from_fn(direction))
        });
        let tmax = std::array::from_fn(|i| {
            let traced = active & (1 << i) != 0;
            rays.get(i)
                .filter(|_| traced)
                .map_or(f32::NEG_INFINITY, |r| r.tmax)
        });
        PacketWalk {
            quads,
            tmin: rays[0].tmin,
            tmax,
            best: [None; N],
            active,
            origin: origin.to_array().map(Vec4::splat),
        }
    }
}

/// The rays of a packet as one, for a box test that answers for all of them: their common
/// origin, and on each axis the least and the greatest of their inverse directions, all of
/// one sign.
///
/// Conservative, in floating point: the rays share the origin, so a slab distance
/// `(bound − origin) · inv` differs between them only in `inv`, and a correctly rounded product
/// is monotonic in each factor. Each ray's distance to a slab therefore lies between the two
/// formed with the least and the greatest inverse, and so each ray's entry (the greatest of
/// its near distances) is at least the packet's least entry, and its exit at most the packet's
/// greatest exit. A ray that meets a box (exit ≥ entry, exit ≥ 0, entry < its tmax) makes the
/// packet meet it against the farthest tmax. Neither factor is ever NaN: bounds less the
/// origin are finite or ±∞ (an empty slot), and inverse directions are finite and nonzero
/// (`safe_inverse`), so no product is 0 · ∞.
struct Frustum {
    inv_least: [Vec4; 3],
    inv_greatest: [Vec4; 3],
    /// Whether the rays run towards −∞ on each axis (then they meet the upper bound first).
    negative: [bool; 3],
}

impl Frustum {
    /// The packet of the rays set in `active`, or `None` where their inverse directions
    /// differ in sign on an axis (or are not finite, or no ray is active).
    #[inline(always)]
    fn new<const N: usize>(rays: &[Ray; N], active: u32) -> Option<Self> {
        let (mut least, mut greatest) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for i in lanes(active) {
            least = least.min(rays[i].inv_direction);
            greatest = greatest.max(rays[i].inv_direction);
        }
        let one_sign = least.cmpgt(Vec3A::ZERO) | greatest.cmplt(Vec3A::ZERO);
        if !(one_sign.all() && least.is_finite() && greatest.is_finite()) {
            return None;
        }
        Some(Frustum {
            inv_least: least.to_array().map(Vec4::splat),
            inv_greatest: greatest.to_array().map(Vec4::splat),
            negative: negative_axes(greatest),
        })
    }

    /// Whether any of the rays may meet each child's box before `tmax` (bit k: child k) and
    /// the least entry into each, from the node's bounds less the origin: [`Slabs`]' test
    /// with each slab distance widened to the interval of the rays' distances.
    #[inline(always)]
    fn test_offsets(&self, offsets: &[Vec4; 6], tmax: f32) -> (Vec4, BVec4A) {
        let products = |a: usize, upper: bool| {
            let offset = if upper { offsets[3 + a] } else { offsets[a] };
            (offset * self.inv_least[a], offset * self.inv_greatest[a])
        };
        let least = |a, upper| {
            let (p, q) = products(a, upper);
            p.min(q)
        };
        let greatest = |a, upper| {
            let (p, q) = products(a, upper);
            p.max(q)
        };
        slab_test(self.negative, (least, greatest), tmax)
    }
}

/// A node's bounds less `origin` (in every lane), axis by axis as `Node::bounds`: the first
/// step of each slab distance `(bound − origin) · inv_direction`.
#[inline(always)]
fn offsets(node: &Node, origin: &[Vec4; 3]) -> [Vec4; 6] {
    std::array::from_fn(|k| node.bounds[k] - origin[k % 3])
}

/// A traversal's stack: of entries for a closest hit, of node indices for occlusion.
trait Stack<T> {
    fn push(&mut self, entry: T);
    fn pop(&mut self) -> Option<T>;
}

impl<T> Stack<T> for Vec<T> {
    #[inline(always)]
    fn push(&mut self, entry: T) {
        Vec::push(self, entry);
    }
    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        Vec::pop(self)
    }
}

/// A fixed stack for trees of depth below `ARRAY_STACK / 3`, not zero-filled: only what was
/// pushed is read.
struct ArrayStack<T> {
    entries: [MaybeUninit<T>; ARRAY_STACK],
    len: usize,
}

impl<T> ArrayStack<T> {
    #[inline(always)]
    fn new() -> Self {
        ArrayStack {
            entries: [const { MaybeUninit::uninit() }; ARRAY_STACK],
            len: 0,
        }
    }
}

impl<T: Copy> Stack<T> for ArrayStack<T> {
    #[inline(always)]
    fn push(&mut self, entry: T) {
        // The tree's depth was checked against the capacity (`Bvh4::shallow`); the index is
        // checked anyway: a panic, never a lost entry.
        self.entries[self.len] = MaybeUninit::new(entry);
        self.len += 1;
    }
    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        self.len = self.len.checked_sub(1)?;
        // SAFETY: every slot below `len` was written by `push` before `len` passed it.
        Some(unsafe { self.entries[self.len].assume_init() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::primitive::Primitive;
    use crate::geometry::test_numbers as random;
    use glam::Vec3;
    use obvhs::{aabb::Aabb, Boundable, BvhBuildParams};
    use std::time::Duration;

    /// Spheres, triangles and axis-aligned parallelograms (boxes flat on one axis) at random,
    /// in BVH order, and the collapsed tree over them.
    fn scene(count: usize, next: &mut impl FnMut() -> f32) -> (Vec<Placed>, Bvh4) {
        let point = |next: &mut dyn FnMut() -> f32| {
            Vec3::new(next() * 8.0 - 4.0, next() * 4.0 - 2.0, next() * 8.0 - 4.0)
        };
        let mut primitives = Vec::new();
        for i in 0..count {
            let primitive = match i % 4 {
                0 => Primitive::Sphere {
                    center: point(next),
                    radius: 0.02 + 0.2 * next(),
                },
                1 => {
                    let corner = point(next);
                    let (u, v) = match i % 3 {
                        0 => (Vec3::X * next(), Vec3::Z * next()),
                        1 => (Vec3::Y * next(), Vec3::Z * next()),
                        _ => (Vec3::X * next(), Vec3::Y * next()),
                    };
                    Primitive::parallelogram(corner, u, v)
                }
                _ => {
                    let v0 = point(next);
                    let e1 = Vec3::new(next(), next(), next()) - 0.5;
                    let e2 = Vec3::new(next(), next(), next()) - 0.5;
                    Primitive::Triangle {
                        v0,
                        e1,
                        e2,
                        triangle: i as u32,
                    }
                }
            };
            primitives.push(Placed {
                primitive,
                shape: 0,
            });
        }
        let params = BvhBuildParams {
            max_prims_per_leaf: 4,
            ..BvhBuildParams::medium_build()
        };
        let bvh = obvhs::bvh2::builder::build_bvh2(&primitives, params, &mut Duration::default());
        let ordered = bvh
            .primitive_indices
            .iter()
            .map(|&i| primitives[i as usize])
            .collect();
        (ordered, Bvh4::collapse(&bvh))
    }

    /// Random rays, a quarter of them with a direction along an axis or in a coordinate
    /// plane (zero components, some `-0.0`), through the scene's extent.
    fn rays(count: usize, next: &mut impl FnMut() -> f32) -> Vec<Ray> {
        (0..count)
            .map(|i| {
                let origin =
                    Vec3::new(next() * 10.0 - 5.0, next() * 5.0 - 2.5, next() * 10.0 - 5.0);
                let mut d = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
                match i % 8 {
                    0 => d.x = 0.0,
                    1 => d.y = -0.0,
                    2 => d = Vec3::new(0.0, d.y, -0.0),
                    _ => {}
                }
                let d = Vec3A::from(d.normalize()) + Vec3A::ZERO;
                Ray::new(Vec3A::from(origin), d, 0.0, 1.0 + 6.0 * next())
            })
            .collect()
    }

    /// The closest hit and the occlusion of each ray are those of a test of every primitive:
    /// the same ray parameter bit for bit, the same primitive unless another meets the ray at
    /// exactly that parameter; with the fixed stack and with the growing one.
    #[test]
    fn traversal_finds_what_testing_every_primitive_finds() {
        let mut next = random();
        let (primitives, mut bvh) = scene(400, &mut next);
        assert!(
            bvh.shallow && depth(&bvh.nodes) > 3,
            "{}",
            depth(&bvh.nodes)
        );
        let (mut hits, mut axis_hits) = (0, 0);
        for (i, ray) in rays(6000, &mut next).into_iter().enumerate() {
            let all: Vec<Crossing> = primitives
                .iter()
                .map(|p| p.primitive.crossing(&ray))
                .collect();
            let first = all
                .iter()
                .enumerate()
                .fold(None, |best: Option<(u32, f32)>, (id, c)| match best {
                    Some((_, b)) if c.t >= b => best,
                    _ if c.t < ray.tmax => Some((id as u32, c.t)),
                    _ => best,
                });
            for shallow in [true, false] {
                bvh.shallow = shallow;
                let found = bvh.closest(&primitives, ray);
                assert_eq!(
                    found.map(|h| h.crossing.t.to_bits()),
                    first.map(|h| h.1.to_bits()),
                    "ray {i}"
                );
                if let (Some(PrimitiveHit { id: a, crossing }), Some((b, _))) = (found, first) {
                    let ties = all.iter().filter(|u| u.t == crossing.t).count();
                    assert!(a == b || ties > 1, "ray {i}: primitive {a} against {b}");
                    // Where on the primitive, as its own test gives it.
                    assert_eq!(crossing, all[a as usize], "ray {i}");
                }
                let free = !all.iter().any(|c| c.t < ray.tmax);
                assert_eq!(bvh.unoccluded(&primitives, ray), free, "ray {i}");
            }
            hits += first.is_some() as u32;
            axis_hits += (first.is_some() && i % 8 < 3) as u32;
        }
        // Rays that hit (are blocked) and rays that miss, axis-parallel ones among the hits,
        // are common enough to matter.
        assert!(
            hits > 500 && hits < 5500 && axis_hits > 100,
            "{hits} {axis_hits}"
        );
    }

    /// A packet's walk finds each active ray's closest hit as the one-ray walk does (the same
    /// parameter bit for bit, the same primitive but at a tie), and nothing for the others:
    /// packets of nearby directions (as a pixel's camera rays, most tested as one) and of
    /// scattered ones (tested ray by ray), with the fixed stack and with the fallback for deep
    /// trees.
    #[test]
    fn a_packet_finds_what_each_ray_finds() {
        let mut next = random();
        let (primitives, mut bvh) = scene(400, &mut next);
        let (mut hits, mut misses, mut ties) = (0, 0, 0);
        let mut walks = [0; 2];
        for round in 0..1500 {
            let origin = Vec3A::new(next() * 10.0 - 5.0, next() * 5.0 - 2.5, next() * 10.0 - 5.0);
            let axis = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let spread = if round % 2 == 0 { 0.02 } else { 2.0 };
            let rays: [Ray; 8] = std::array::from_fn(|_| {
                let jitter = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5) * spread;
                let d = (axis + jitter).normalize() + Vec3A::ZERO;
                Ray::new(
                    origin,
                    d,
                    0.0,
                    if round % 3 == 0 { 4.0 } else { f32::INFINITY },
                )
            });
            let active = [0xff, 0x0f, 0xa5, 0x01][round % 4];
            bvh.shallow = round % 5 != 0;
            walks[Frustum::new(&rays, active).is_some() as usize] += bvh.shallow as u32;
            let packet = bvh.closest_packet(&primitives, rays, active);
            for (i, (&ray, found)) in rays.iter().zip(packet).enumerate() {
                if active & (1 << i) == 0 {
                    assert!(found.is_none(), "round {round}, inactive ray {i}");
                    continue;
                }
                let alone = bvh.closest(&primitives, ray);
                assert_eq!(
                    found.map(|h| h.crossing.t.to_bits()),
                    alone.map(|h| h.crossing.t.to_bits()),
                    "round {round}, ray {i}"
                );
                if let (Some(PrimitiveHit { id: a, crossing }), Some(PrimitiveHit { id: b, .. })) =
                    (found, alone)
                {
                    let tie = primitives
                        .iter()
                        .filter(|p| p.primitive.intersect(&ray) == crossing.t)
                        .count()
                        > 1;
                    assert!(a == b || tie, "round {round}, ray {i}: {a} against {b}");
                    let own = primitives[a as usize].primitive.crossing(&ray);
                    assert_eq!(crossing, own, "round {round}, ray {i}");
                    ties += tie as u32;
                }
                hits += found.is_some() as u32;
                misses += found.is_none() as u32;
            }
        }
        // Both walks are taken: ray by ray, and as a packet.
        assert!(
            hits > 1000 && misses > 1000 && walks[0] > 200 && walks[1] > 200,
            "{hits} hits, {misses} misses, {ties} ties, walks {walks:?}"
        );
    }

    /// A packet of shadow rays from one point is unoccluded ray by ray as each ray alone is,
    /// and says nothing of the rays not traced: rays scattered over the sphere (a shading
    /// point's lights) and nearby ones, ending before and past their blockers, with the fixed
    /// stack and with the fallback for deep trees.
    #[test]
    fn a_shadow_packet_is_each_ray_alone() {
        let mut next = random();
        let (primitives, mut bvh) = scene(400, &mut next);
        let (mut free, mut blocked) = (0, 0);
        for round in 0..1500 {
            let origin = Vec3A::new(next() * 10.0 - 5.0, next() * 5.0 - 2.5, next() * 10.0 - 5.0);
            let axis = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let spread = if round % 2 == 0 { 0.05 } else { 2.0 };
            let rays: [Ray; 8] = std::array::from_fn(|_| {
                let jitter = Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5) * spread;
                let d = (axis + jitter).normalize() + Vec3A::ZERO;
                Ray::new(origin, d, 0.0, 0.5 + 12.0 * next())
            });
            let active = [0xff, 0x0f, 0xa5, 0x01, 0x07][round % 5];
            bvh.shallow = round % 7 != 0;
            let visible = bvh.unoccluded_packet(&primitives, rays, active);
            assert_eq!(visible & !active, 0, "round {round}: a ray not traced");
            for i in lanes(active) {
                let alone = bvh.unoccluded(&primitives, rays[i]);
                assert_eq!(visible & (1 << i) != 0, alone, "round {round}, ray {i}");
                free += alone as u32;
                blocked += !alone as u32;
            }
        }
        assert!(
            free > 1000 && blocked > 500,
            "{free} free, {blocked} blocked"
        );
    }

    /// A packet's box test meets every box that one of its rays meets, and enters no later
    /// than the earliest of them: nearby rays (a pixel's) and scattered ones of one sign, boxes
    /// flat on an axis or two, directions with a zero component, origins on a box's face, and
    /// rays ending before, at and past their hits. It still misses most boxes that no ray meets.
    #[test]
    fn a_packets_box_test_meets_what_its_rays_meet() {
        let mut next = random();
        let (mut met, mut missed, mut culled) = (0, 0, 0);
        for round in 0..4000 {
            let mut node = empty_node();
            for lane in 0..4 - round % 2 {
                let lo = Vec3A::new(next(), next(), next()) * 4.0 - 2.0;
                let mut extent = Vec3A::new(next(), next(), next()) * 2.0;
                for a in 0..(round + lane) % 3 {
                    extent[(round + a) % 3] = 0.0;
                }
                for a in 0..3 {
                    node.bounds[a][lane] = lo[a];
                    node.bounds[3 + a][lane] = lo[a] + extent[a];
                }
            }
            let mut origin = Vec3A::new(next(), next(), next()) * 8.0 - 4.0;
            if round % 5 == 0 {
                origin.x = node.bounds[0][0];
            }
            // Aimed at a point in and around one of the boxes.
            let k = round % (4 - round % 2);
            let lo = Vec3A::new(node.bounds[0][k], node.bounds[1][k], node.bounds[2][k]);
            let hi = Vec3A::new(node.bounds[3][k], node.bounds[4][k], node.bounds[5][k]);
            let jitter = Vec3A::new(next(), next(), next()) * 1.4 - 0.7;
            let mut aim = (lo + hi) * 0.5 + (hi - lo + 0.1) * jitter - origin;
            if round % 7 == 0 {
                // Some rays run along y = const below: y ≥ 0 for all, as +0 is positive.
                aim.y = aim.y.abs();
            }
            let spread = [0.002, 0.05, 0.5][round % 3];
            let rays: [Ray; 8] = std::array::from_fn(|i| {
                let jitter = Vec3A::new(next(), next(), next()) - 0.5;
                let mut d = aim.normalize() + jitter * spread;
                // Every sign as the aim's.
                d = d.abs() * Vec3A::select(aim.cmplt(Vec3A::ZERO), -Vec3A::ONE, Vec3A::ONE);
                if round % 7 == 0 && i % 2 == 0 {
                    d.y = 0.0;
                }
                Ray::new(origin, d.normalize() + Vec3A::ZERO, 0.0, 1.0 + 6.0 * next())
            });
            let active = [0xff, 0x0f, 0xa5, 0x01][round % 4];
            let Some(frustum) = Frustum::new(&rays, active) else {
                panic!("round {round}: rays of one sign make a packet")
            };
            let offsets = offsets(&node, &origin.to_array().map(Vec4::splat));
            let far = lanes(active)
                .map(|i| rays[i].tmax)
                .fold(f32::NEG_INFINITY, f32::max);
            let (entry, hits) = frustum.test_offsets(&offsets, far);
            let mut any = BVec4A::FALSE;
            for i in lanes(active) {
                let (near, hit) = Slabs::new(&rays[i]).test_offsets(&offsets, rays[i].tmax);
                any |= hit;
                for lane in 0..4 {
                    if hit.test(lane) {
                        assert!(hits.test(lane), "round {round}, ray {i}, box {lane}");
                        assert!(entry[lane] <= near[lane], "round {round}, ray {i}");
                    }
                }
            }
            met += any.bitmask().count_ones();
            missed += (!any & !hits).bitmask().count_ones();
            culled += (hits & !any).bitmask().count_ones();
        }
        // Rays meet boxes often; where none does, the packet's test mostly says so too.
        assert!(
            met > 500 && missed > 4 * culled,
            "{met} met, {missed} missed, {culled} not"
        );
    }

    /// The children met by any ray are the nonzero bytes, for every byte value in each place.
    #[test]
    fn the_children_met_are_the_nonzero_bytes() {
        for byte in 0..=255u32 {
            for place in 0..4 {
                let met =
                    byte << (8 * place) | (byte.reverse_bits() >> 24) << (8 * ((place + 2) % 4));
                let expected =
                    (0..4).fold(0, |m, k| m | u32::from((met >> (8 * k)) & 0xff != 0) << k);
                assert_eq!(children_met(met), expected, "{met:#010x}");
            }
        }
    }

    /// Rays whose directions differ in sign on an axis are not a packet.
    #[test]
    fn rays_of_two_signs_are_not_a_packet() {
        let ray = |d: Vec3A| Ray::new(Vec3A::ZERO, d.normalize(), 0.0, f32::INFINITY);
        let rays = [
            ray(Vec3A::new(0.3, 0.2, 1.0)),
            ray(Vec3A::new(0.3, -0.2, 1.0)),
        ];
        assert!(Frustum::new(&rays, 0b11).is_none());
        assert!(Frustum::new(&rays, 0b01).is_some());
        assert!(Frustum::new(&rays, 0b10).is_some());
    }

    /// Each lane's box test is obvhs' `Aabb::intersect_ray` followed by `< tmax` (as its
    /// `Bvh2` traversal uses it), entry distance bit for bit where it hits; on boxes flat on an
    /// axis or two, rays along axes, and origins on a box's face.
    #[test]
    fn node_test_is_obvhs_box_test_in_each_lane() {
        let mut next = random();
        let (mut agreed, mut flat_hits) = ([0; 2], 0);
        for round in 0..4000 {
            let mut boxes = [Aabb::empty(); 4];
            let mut node = empty_node();
            for (lane, b) in boxes.iter_mut().enumerate() {
                let lo = Vec3A::new(next(), next(), next()) * 4.0 - 2.0;
                let mut extent = Vec3A::new(next(), next(), next()) * 2.0;
                // Flat on one axis, on two, or none.
                for a in 0..(round + lane) % 3 {
                    extent[(round + a) % 3] = 0.0;
                }
                *b = Aabb::new(lo, lo + extent);
                for a in 0..3 {
                    node.bounds[a][lane] = b.min[a];
                    node.bounds[3 + a][lane] = b.max[a];
                }
            }
            let mut origin = Vec3A::new(next(), next(), next()) * 8.0 - 4.0;
            if round % 5 == 0 {
                origin.x = boxes[0].min.x;
            }
            // Aimed at a point in and around one of the boxes.
            let aim = &boxes[round % 4];
            let jitter = Vec3A::new(next(), next(), next()) * 1.4 - 0.7;
            let mut d = aim.center() + (aim.diagonal() + 0.1) * jitter - origin;
            if round % 4 == 0 {
                d[round % 3] = 0.0;
            }
            let tmax = 2.0 + 6.0 * next();
            let ray = Ray::new(origin, d.normalize() + Vec3A::ZERO, 0.0, tmax);
            let (entry, hits) = Slabs::new(&ray).test(&node, tmax);
            for (lane, b) in boxes.iter().enumerate() {
                let theirs = b.intersect_ray(&ray);
                let hit = hits & (1 << lane) != 0;
                assert_eq!(hit, theirs < tmax, "round {round}, lane {lane}");
                if hit {
                    assert_eq!(entry[lane].to_bits(), theirs.to_bits(), "round {round}");
                }
                agreed[hit as usize] += 1;
                let flat = b.diagonal().min_element() == 0.0;
                flat_hits += (hit && flat) as u32;
            }
        }
        // Misses, hits, and hits of flat boxes (where the exit equals the entry) are common.
        assert!(
            agreed[0] > 2000 && agreed[1] > 500 && flat_hits > 200,
            "{agreed:?} {flat_hits}"
        );
    }

    /// A scene of one leaf (the tree's root is a leaf) and a scene of one primitive.
    #[test]
    fn a_tree_that_is_one_leaf() {
        let mut next = random();
        for count in [1, 3] {
            let (primitives, bvh) = scene(count, &mut next);
            assert_eq!(bvh.nodes.len(), 1);
            let mut hits = 0;
            // Each ray aimed near a primitive's box.
            for (i, mut ray) in rays(3000, &mut next).into_iter().enumerate() {
                let aabb = primitives[i % count].aabb();
                let jitter = Vec3A::new(next(), next(), next()) - 0.5;
                let target = aabb.center() + aabb.diagonal() * jitter;
                ray = Ray::new(ray.origin, (target - ray.origin).normalize(), 0.0, ray.tmax);
                let all = primitives.iter().map(|p| p.primitive.intersect(&ray));
                let t = all.fold(f32::INFINITY, f32::min);
                assert_eq!(
                    bvh.closest(&primitives, ray).map(|h| h.crossing.t),
                    (t < ray.tmax).then_some(t)
                );
                assert_eq!(bvh.unoccluded(&primitives, ray), t >= ray.tmax);
                hits += (t < ray.tmax) as usize;
            }
            assert!(hits > 100 && hits < 2900, "{count} primitives: {hits} hits");
        }
    }
}
