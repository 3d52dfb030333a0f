//! Basis render cost of each material relative to Lambertian, on one scene: two spheres of the
//! material under test on a Lambertian floor, a point light, a sun, ambient and the city map
//! (SH order 4, shadowed transfer), 240×180 at 16 spp. Also the cost of interreflection
//! (`max_bounces` 2 and 3) on the Lambertian scene, of subsurface scattering and of fluorescence
//! (whose cross-channel terms triple the term count). The median of 5 renders per row; prints a
//! table. Run with `cargo bench --bench materials`.

mod common;

use relight::material::write_merl;
use relight::material::{Brdf, Phong};
use relight::{render_basis, NoProgress, Plan, Scene};
use std::time::Instant;

/// Lights and ambient on top of the shared scene.
const LIGHTS: &str = r#"
[[light]]
name = "key"
type = "point"
position = [2.0, 3.0, 2.0]
intensity = 20.0

[[light]]
name = "sun"
type = "directional"
direction = [-0.3, -1.0, -0.4]
irradiance = 1.0

[ambient]
color = [0.05, 0.05, 0.05]
"#;

/// Material "m" from `body`; a relative `file` (the MERL table) resolves against `base`.
fn scene(body: &str, max_bounces: u32, base: &std::path::Path) -> Scene {
    let render =
        format!("width = 240\nheight = 180\nspp = 16\nsh_order = 4\nmax_bounces = {max_bounces}");
    let body = body.replace("file = \"", &format!("file = \"{}/", base.display()));
    let material = format!("[[material]]\nname = \"m\"\n{body}");
    common::two_spheres_under_city(&render, &material, LIGHTS, "none")
}

/// The median render time and the basis's term count.
fn median_seconds(scene: &Scene) -> (f64, usize) {
    let plan = Plan::new(scene);
    render_basis(scene, &plan, &NoProgress).expect("warm-up render");
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(render_basis(scene, &plan, &NoProgress).expect("render"));
            start.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let terms = render_basis(scene, &plan, &NoProgress)
        .expect("render")
        .terms
        .len();
    (times[2], terms)
}

/// A fluorescent "m" (the black_light preset) over a Lambertian base "m_base".
const FLUORESCENT: &str = "type = \"fluorescent\"\nbase = \"m_base\"\npreset = \"black_light\"\n\n[[material]]\nname = \"m_base\"\ntype = \"lambert\"\nalbedo = [0.7, 0.6, 0.1]";

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    // A MERL table of a Phong (n = 20) plastic, tabulated by the library's own writer.
    let phong = Phong {
        diffuse: glam::Vec3::new(0.4, 0.2, 0.1),
        specular: glam::Vec3::splat(0.3),
        exponent: 20.0,
    };
    write_merl(&dir.path().join("phong.binary"), |wo, wi| {
        phong.eval(wo, wi)
    })
    .expect("MERL file");
    let rows: [(&str, &str, u32); 16] = [
        ("lambert", "type = \"lambert\"\nalbedo = [0.7, 0.6, 0.5]", 1),
        ("phong n = 50", "type = \"phong\"\ndiffuse = [0.5, 0.1, 0.1]\nspecular = [0.4, 0.4, 0.4]\nexponent = 50.0", 1),
        ("blinn_phong n = 200", "type = \"blinn_phong\"\ndiffuse = [0.5, 0.1, 0.1]\nspecular = [0.4, 0.4, 0.4]\nexponent = 200.0", 1),
        ("roughconductor beckmann α = 0.2", "type = \"torrance_sparrow\"\ndistribution = \"beckmann\"\nalpha = 0.2\neta = [0.2, 0.92, 1.1]\nk = [3.9, 2.45, 2.14]", 1),
        ("roughconductor ggx α = 0.2", "type = \"torrance_sparrow\"\ndistribution = \"ggx\"\nalpha = 0.2\neta = [0.2, 0.92, 1.1]\nk = [3.9, 2.45, 2.14]", 1),
        ("roughplastic ggx α = 0.2", "type = \"torrance_sparrow\"\ndistribution = \"ggx\"\nalpha = 0.2\nior = 1.5\ndiffuse_reflectance = [0.5, 0.1, 0.1]", 1),
        ("v-groove beckmann α = 0.2", "type = \"torrance_sparrow\"\nmasking = \"v_groove\"\nalpha = 0.2\nior = 1.5\ndiffuse_reflectance = [0.5, 0.1, 0.1]", 1),
        ("measured (MERL, tabulated phong)", "type = \"measured\"\nfile = \"phong.binary\"", 1),
        ("mirror", "type = \"mirror\"\nreflectance = [0.9, 0.9, 0.9]", 1),
        ("lambert, max_bounces = 2", "type = \"lambert\"\nalbedo = [0.7, 0.6, 0.5]", 2),
        ("lambert, max_bounces = 3", "type = \"lambert\"\nalbedo = [0.7, 0.6, 0.5]", 3),
        ("subsurface (marble, 10 mm per unit)", "type = \"subsurface\"\npreset = \"marble\"\nscale = 10.0", 1),
        ("subsurface (skin1, coat α = 0.3)", "type = \"subsurface\"\npreset = \"skin1\"\nscale = 10.0\nalpha = 0.3", 1),
        ("subsurface (marble), max_bounces = 2", "type = \"subsurface\"\npreset = \"marble\"\nscale = 10.0", 2),
        ("fluorescent (black_light over lambert)", FLUORESCENT, 1),
        ("fluorescent (black_light over lambert), max_bounces = 2", FLUORESCENT, 2),
    ];
    println!(
        "Basis render, 240×180, 16 spp, 2 lights + ambient + SH order 4 (28 terms of their own), median of 5:\n"
    );
    println!("| material of the two spheres | terms | basis render | relative to lambert |");
    println!("|---|---|---|---|");
    let mut lambert = None;
    for (name, material, bounces) in rows {
        let (seconds, terms) = median_seconds(&scene(material, bounces, dir.path()));
        let base = *lambert.get_or_insert(seconds);
        println!(
            "| {name} | {terms} | {:.0} ms | {:.2}× |",
            seconds * 1e3,
            seconds / base
        );
    }
}
