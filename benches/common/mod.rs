//! The scene the environment and material benches share: two spheres of material `m` on a
//! Lambertian floor under the city map (`scenes/env/city.exr`, shadowed), seen from the front.
#![allow(dead_code)] // each bench binary uses its own subset

use relight::Scene;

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
