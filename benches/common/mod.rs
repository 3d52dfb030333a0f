//! What the environment, material and wavelet benches share: two spheres of material `m` on a
//! Lambertian floor under the city map (`scenes/env/city.exr`, shadowed), seen from the front;
//! the pixels that see a surface and the relative RMSE over them; a timer.
#![allow(dead_code)] // each bench binary uses its own subset

use relight::{BasisSet, Image, Scene};
use std::time::Instant;

/// The scene with `render` as the `[render]` table's body, `material` defining material "m",
/// `extra` appended (lights, ambient) and `window` the environment's ringing window.
pub fn two_spheres_under_city(render: &str, material: &str, extra: &str, window: &str) -> Scene {
    let text = format!(
        r#"
[render]
{render}

[camera]
position = [0.0, 2.2, 5.0]
look_at = [0.0, 0.0, 0.0]
fov_y = 40.0

{material}

[[material]]
name = "floor"
type = "lambert"
albedo = [0.6, 0.6, 0.6]

[[shape]]
type = "sphere"
center = [-0.9, 0.0, 0.0]
radius = 0.9
material = "m"

[[shape]]
type = "sphere"
center = [1.0, -0.35, 0.5]
radius = 0.55
material = "m"

[[shape]]
type = "quad"
corner = [-8.0, -0.9, 8.0]
u = [16.0, 0.0, 0.0]
v = [0.0, 0.0, -16.0]
material = "floor"

{extra}

[environment]
file = "{city}"
shadows = true
window = "{window}"
"#,
        city = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/env/city.exr"),
    );
    let base = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
    Scene::from_toml(&text, "bench.toml", base).expect("bench scene")
}

/// Relative RMSE of `image` against `reference` over the pixels where `surface` holds.
pub fn relative_rmse(image: &Image, reference: &Image, surface: &[bool]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (i, (a, b)) in image
        .as_slice()
        .chunks_exact(3)
        .zip(reference.as_slice().chunks_exact(3))
        .enumerate()
    {
        if surface[i] {
            for c in 0..3 {
                num += ((a[c] - b[c]) as f64).powi(2);
                den += (b[c] as f64).powi(2);
            }
        }
    }
    (num / den).sqrt()
}

/// `f()` and the seconds it took.
pub fn time<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let out = f();
    (out, start.elapsed().as_secs_f64())
}

/// The pixels of an environment basis whose camera samples all hit a surface (no direction
/// term).
pub fn surface_pixels(basis: &BasisSet) -> Vec<bool> {
    let background = basis.background.as_ref().expect("an environment basis");
    let throughput = background.throughput.as_slice().expect("standard layout");
    throughput.chunks_exact(3).map(|t| t[0] == 0.0).collect()
}
