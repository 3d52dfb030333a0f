//! Extremes to survive (docs/accuracy.md): every case gives finite values that match a
//! closed form or a rescaled ordinary case, or a clear one-line error — never NaN, Inf, a panic
//! or silently wrong pixels. Every tolerance is argued beside its assertion; `U` is the f32 unit
//! roundoff 2⁻²⁴ and `γ_n = n·u/(1 − n·u) ≤ 1.01·n·u` (Higham, *Accuracy and Stability*, §3.1).
//!
//! - `scale.rs`: intensities and weights from 1e-30 to 1e30, EXR round trips, overflow → error,
//!   f16 overflow → error.
//! - `near_light.rs`: a point light 1e-6 above a surface, on it, at the shadow-ray origin.
//! - `materials.rs`: Phong exponents 0 and 1e6, grazing incidence cosθ = 1e-7, microfacet
//!   roughness 1e-6 and 1 (Beckmann and GGX) at the closed-form peak.
//! - `sh_order.rs`: SH orders 20 and 30 under a sun 1e6× the sky, ringing with and without a window.
//! - `degenerate.rs`: zero-area and coincident-vertex triangles, zero-length normals, a camera
//!   inside a sphere, 1×1 images, the memory budget of a 4096² basis.

mod common;
use common::*;
use glam::DVec3;
use relight::lighting::Weight;
use relight::{BasisSet, Image, Scene};

#[path = "extremes/degenerate.rs"]
mod degenerate;
#[path = "extremes/materials.rs"]
mod materials;
#[path = "extremes/near_light.rs"]
mod near_light;
#[path = "extremes/scale.rs"]
mod scale;
#[path = "extremes/sh_order.rs"]
mod sh_order;

/// Half the smallest subnormal spacing: the absolute error of one rounding whose result is
/// subnormal (there the relative bound `u` does not hold).
const ETA: f64 = f64::from_bits((1023 - 150) << 52); // 2⁻¹⁵⁰

/// `header` with the camera's `up` along −z, for cameras looking straight down (−y).
fn down_header(width: u32, height: u32, spp: u32, sampler: &str, eye: [f32; 3]) -> String {
    let target = [eye[0], 0.0, eye[2]];
    header(width, height, spp, sampler, eye, target)
        .replace("up = [0.0, 1.0, 0.0]", "up = [0.0, 0.0, -1.0]")
}

/// Adds `line` to the `[render]` table of a scene built by `header`.
fn with_render(text: &str, line: &str) -> String {
    text.replacen("[render]\n", &format!("[render]\n{line}\n"), 1)
}

/// The relit image of `weights` (no direction term).
fn relit(basis: &BasisSet, weights: &[Weight]) -> Image {
    let mut image = Image::new(basis.meta.width, basis.meta.height);
    basis.relight_into(weights, &mut image).unwrap();
    image
}

/// Panics on the first non-finite value of `values`, naming `what` and the index.
fn assert_finite<'a>(values: impl IntoIterator<Item = &'a f32>, what: &str) {
    for (i, v) in values.into_iter().enumerate() {
        assert!(v.is_finite(), "{what}: value {i} is {v}");
    }
}

/// The centre ray of pixel (x, y), exactly as the renderer forms it (f32), widened to f64.
fn centre_ray(scene: &Scene, x: u32, y: u32) -> (DVec3, DVec3) {
    let (w, h) = (scene.render.width, scene.render.height);
    let d = scene.camera.direction(x as f32 + 0.5, y as f32 + 0.5, w, h);
    (scene.camera.position.as_dvec3(), d.as_dvec3())
}

/// `|got − want| ≤ rel·|want|`, with a message.
fn assert_rel(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: {got:e} vs {want:e} (relative error {:e}, allowed {rel:e})",
        (got - want).abs() / want.abs()
    );
}

/// Albedo of the Lambertian test surfaces.
const ALBEDO: [f32; 3] = [0.8, 0.5, 0.25];

/// The ground plane y = 0 (20 units across, normal +y) under `lights`, seen straight down from
/// (0, 2, 0) at pixel centres: with an odd size, the centre pixel's ray is exactly −y and hits
/// exactly (0, 0, 0) (the quad's parameters are 1/2, 1/2).
fn over_ground(lights: &str, size: u32) -> String {
    down_header(size, size, 1, "center", [0.0, 2.0, 0.0])
        + &lambert("m", ALBEDO)
        + &ground(0.0, "m")
        + lights
}
