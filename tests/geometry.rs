//! Ray tracing through the obvhs BVH: the known obvhs 0.4 pitfalls (rays with `-0.0`
//! direction components), agreement with brute force, and shadow rays free of self-hits.

use glam::Vec3;
use relight::geometry::{
    offset_origin, SceneGeometry, Shading, Shape, ShapeGeometry, TriangleMesh,
};
use std::sync::Arc;

/// A deterministic stream of floats in [0, 1) (xorshift; tests need no entropy).
struct Stream(u64);
impl Stream {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0;
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

/// An n×n grid of quads (2n² triangles) in a horizontal plane through `center`, 2s across.
fn grid(n: usize, s: f32, center: Vec3) -> Shape {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(
                center
                    + Vec3::new(
                        -s + 2.0 * s * i as f32 / n as f32,
                        0.0,
                        -s + 2.0 * s * j as f32 / n as f32,
                    ),
            );
        }
    }
    let mut triangles = Vec::new();
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            triangles.push([at(i, j), at(i, j + 1), at(i + 1, j)]);
            triangles.push([at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)]);
        }
    }
    let mesh = TriangleMesh::new(positions, None, triangles);
    Shape {
        material: 0,
        geometry: ShapeGeometry::Mesh {
            mesh: Arc::new(mesh),
            shading: Shading::Flat,
        },
    }
}

fn sphere(center: Vec3, radius: f32) -> Shape {
    Shape {
        material: 0,
        geometry: ShapeGeometry::Sphere { center, radius },
    }
}

#[test]
fn rays_with_negative_zero_components_hit() {
    // obvhs 0.4.0's CwBvh misses these; the BVH wrapper must not (checked on an upgrade).
    let geometry = SceneGeometry::build(&[
        grid(32, 4.0, Vec3::ZERO),
        sphere(Vec3::new(0.0, 3.0, 0.0), 0.5),
    ]);
    assert!(
        geometry.primitive_count() > 2000,
        "enough triangles for interior BVH nodes"
    );
    let down = Vec3::new(-0.0, -1.0, -0.0);
    assert!(down.x.is_sign_negative() && down.z.is_sign_negative());
    let mut hits = 0;
    for j in 0..20 {
        for i in 0..20 {
            let origin = Vec3::new(-3.9 + 0.41 * i as f32, 1.0, -3.9 + 0.41 * j as f32);
            let hit = geometry
                .closest(origin, down)
                .expect("straight-down ray must hit the grid");
            assert!(
                (hit.position.y).abs() < 1e-6
                    && (hit.position - Vec3::new(origin.x, 0.0, origin.z)).length() < 1e-5
            );
            assert!(
                !geometry.unoccluded(origin, down, 2.0),
                "shadow query with -0.0 components"
            );
            hits += 1;
        }
    }
    let hit = geometry.closest(Vec3::new(0.0, 10.0, 0.0), down).unwrap();
    assert!(
        (hit.position.y - 3.5).abs() < 1e-5,
        "the sphere is the first hit from above"
    );
    assert_eq!(hits, 400);
}

#[test]
fn bvh_agrees_with_brute_force() {
    let mut rng = Stream(0x9e37_79b9_7f4a_7c15);
    let mut shapes = vec![grid(8, 3.0, -Vec3::Y)];
    for _ in 0..40 {
        let c = Vec3::new(
            rng.next() * 6.0 - 3.0,
            rng.next() * 3.0 - 0.5,
            rng.next() * 6.0 - 3.0,
        );
        shapes.push(sphere(c, 0.05 + 0.4 * rng.next()));
    }
    let geometry = SceneGeometry::build(&shapes);
    let solo: Vec<SceneGeometry> = shapes
        .iter()
        .map(|s| SceneGeometry::build(std::slice::from_ref(s)))
        .collect();
    for _ in 0..2000 {
        let origin = Vec3::new(
            rng.next() * 10.0 - 5.0,
            rng.next() * 6.0 - 1.0,
            rng.next() * 10.0 - 5.0,
        );
        let direction = rng.unit();
        let best = solo
            .iter()
            .filter_map(|g| g.closest(origin, direction))
            .map(|h| (h.position - origin).length())
            .fold(f32::INFINITY, f32::min);
        match geometry.closest(origin, direction) {
            // Same primitive tests either way; positions are recomputed from the primitive, so
            // distances agree to a few ulps of the scene scale (~1e-6).
            Some(hit) => assert!(
                ((hit.position - origin).length() - best).abs() < 1e-4,
                "{} vs {best}",
                (hit.position - origin).length()
            ),
            None => assert!(best.is_infinite(), "BVH missed a hit at {best}"),
        }
    }
}

#[test]
fn shadow_rays_do_not_hit_the_surface_they_leave() {
    // Convex shapes alone in the scene: any ray leaving the lit side must escape. Far from the
    // origin too, where hit points carry larger absolute rounding errors.
    let mut rng = Stream(42);
    for offset in [Vec3::ZERO, Vec3::new(1e3, -2e3, 5e2), Vec3::splat(3e4)] {
        for shape in [
            sphere(offset, 1.0),
            sphere(offset, 1e-3),
            grid(16, 2.0, offset),
        ] {
            let geometry = SceneGeometry::build(std::slice::from_ref(&shape));
            let scale = match shape.geometry {
                ShapeGeometry::Sphere { radius, .. } => radius,
                _ => 2.0,
            };
            let mut tested = 0;
            for _ in 0..3000 {
                let target = offset + rng.unit() * scale * 0.5;
                let origin = target + rng.unit() * scale * 10.0;
                let Some(hit) = geometry.closest(origin, (target - origin).normalize()) else {
                    continue;
                };
                let light = rng.unit();
                if light.dot(hit.geometric_normal) <= 1e-3 {
                    continue;
                }
                let start = offset_origin(hit.position, hit.geometric_normal, hit.error_scale);
                assert!(
                    geometry.unoccluded(start, light, f32::INFINITY),
                    "self-hit at {} (normal {})",
                    hit.position,
                    hit.geometric_normal
                );
                tested += 1;
            }
            assert!(tested > 300, "{tested} shadow rays tested");
        }
    }
}
