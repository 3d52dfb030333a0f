//! Where the highlight sits: on a glossy sphere under a directional light, the brightest pixel
//! is where the mirror direction of the light meets the camera — the point p = c + R·n whose
//! normal n halves the angle between the light direction l and the view v(p) = (e − p)/|e − p|.
//! n is found by iterating n ← normalize(l + v(c + R·n)) (a contraction for a camera outside
//! the sphere), p projected to the image with the camera's own projection.

mod common;

use common::*;
use glam::Vec3;

const W: u32 = 160;
const H: u32 = 120;
const CENTER: Vec3 = Vec3::new(0.2, -0.1, 0.0);
const RADIUS: f32 = 1.0;

/// The image position of the mirror point for a light travelling along `travel`.
fn mirror_point(eye: Vec3, travel: Vec3, scene: &relight::Scene) -> (f32, f32) {
    let l = -travel.normalize();
    let mut n = (l + (eye - CENTER).normalize()).normalize();
    for _ in 0..100 {
        n = (l + (eye - (CENTER + RADIUS * n)).normalize()).normalize();
    }
    scene
        .camera
        .project(CENTER + RADIUS * n, W, H)
        .expect("the mirror point faces the camera")
}

fn brightest(image: &relight::Image) -> (u32, u32) {
    let mut best = (0, 0, f32::MIN);
    for y in 0..H {
        for x in 0..W {
            let v: f32 = image.pixel(x, y).iter().sum();
            if v > best.2 {
                best = (x, y, v);
            }
        }
    }
    (best.0, best.1)
}

#[test]
fn the_brightest_pixel_is_where_the_mirror_direction_meets_the_camera() {
    let eye = Vec3::new(0.0, 0.8, 5.0);
    for (model, travel) in [
        ("phong", Vec3::new(-0.4, -0.7, -0.6)),
        ("phong", Vec3::new(0.6, -0.3, -0.9)),
        ("blinn_phong", Vec3::new(-0.4, -0.7, -0.6)),
        ("blinn_phong", Vec3::new(0.3, 0.5, -0.8)),
    ] {
        // Specular only (kd = 0): a diffuse part would pull the maximum towards the light.
        let material =
            phong("m", [0.0; 3], [0.8; 3], 400.0).replace("\"phong\"", &format!("\"{model}\""));
        let text = header(W, H, 1, "center", eye.to_array(), [0.0; 3])
            + &material
            + &sphere(CENTER.to_array(), RADIUS, "m")
            + &directional("sun", travel.to_array(), 1.0, [1.0; 3]);
        let scene = scene(&text);
        let basis = basis(&scene);
        let image = basis.relight(&basis.default_weights()).unwrap();
        let (px, py) = mirror_point(eye, travel, &scene);
        let (bx, by) = brightest(&image);
        // The pixel whose centre is nearest the closed-form point, ± 1: the lobe's cosθi factor
        // moves the maximum by ~tanθ/n rad (≈ 0.1 pixel here), and the peak may fall between
        // two pixel centres.
        let (dx, dy) = (bx as f32 + 0.5 - px, by as f32 + 0.5 - py);
        assert!(
            dx.abs() <= 1.0 && dy.abs() <= 1.0,
            "{model}, light {travel}: brightest pixel ({bx}, {by}), mirror point ({px:.2}, {py:.2})"
        );
    }
}
