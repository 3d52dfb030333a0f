//! Fixture builders shared by the integration tests: small scenes as TOML text.
#![allow(dead_code)] // each test binary uses a different subset of the builders

use relight::{render_basis, BasisSet, NoProgress, Plan, Scene};

/// `[render]` + `[camera]` looking from `eye` at `target`.
pub fn header(
    width: u32,
    height: u32,
    spp: u32,
    sampler: &str,
    eye: [f32; 3],
    target: [f32; 3],
) -> String {
    format!(
        "[render]\nwidth = {width}\nheight = {height}\nspp = {spp}\nsampler = \"{sampler}\"\nseed = 3\n\n\
         [camera]\nposition = {}\nlook_at = {}\nup = [0.0, 1.0, 0.0]\nfov_y = 40.0\n\n",
        v(eye),
        v(target)
    )
}

pub fn v(a: [f32; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2])
}

pub fn lambert(name: &str, albedo: [f32; 3]) -> String {
    format!(
        "[[material]]\nname = \"{name}\"\ntype = \"lambert\"\nalbedo = {}\n\n",
        v(albedo)
    )
}

pub fn phong(name: &str, diffuse: [f32; 3], specular: [f32; 3], exponent: f32) -> String {
    format!(
        "[[material]]\nname = \"{name}\"\ntype = \"phong\"\ndiffuse = {}\nspecular = {}\nexponent = {exponent:?}\n\n",
        v(diffuse),
        v(specular)
    )
}

/// A `subsurface` material of a preset, `scale` mm per unit, with a GGX coat of roughness
/// `coat` if given.
pub fn subsurface(name: &str, preset: &str, scale: f32, coat: Option<f32>) -> String {
    let coat = coat.map_or(String::new(), |a| format!("alpha = {a:?}\n"));
    format!(
        "[[material]]\nname = \"{name}\"\ntype = \"subsurface\"\npreset = \"{preset}\"\nscale = {scale:?}\n{coat}\n"
    )
}

pub fn sphere(center: [f32; 3], radius: f32, material: &str) -> String {
    format!("[[shape]]\ntype = \"sphere\"\ncenter = {}\nradius = {radius:?}\nmaterial = \"{material}\"\n\n", v(center))
}

pub fn quad(corner: [f32; 3], u: [f32; 3], w: [f32; 3], material: &str) -> String {
    format!(
        "[[shape]]\ntype = \"quad\"\ncorner = {}\nu = {}\nv = {}\nmaterial = \"{material}\"\n\n",
        v(corner),
        v(u),
        v(w)
    )
}

/// A ground quad at height `y`, 20 units across, normal +y.
pub fn ground(y: f32, material: &str) -> String {
    quad(
        [-10.0, y, 10.0],
        [20.0, 0.0, 0.0],
        [0.0, 0.0, -20.0],
        material,
    )
}

pub fn mesh(file: &str, shading: &str, material: &str) -> String {
    format!("[[shape]]\ntype = \"mesh\"\nfile = \"{file}\"\nshading = \"{shading}\"\nmaterial = \"{material}\"\n\n")
}

pub fn point(
    name: &str,
    position: [f32; 3],
    intensity: f32,
    color: [f32; 3],
    attenuation: [f32; 3],
) -> String {
    format!(
        "[[light]]\nname = \"{name}\"\ntype = \"point\"\nposition = {}\nintensity = {intensity:?}\ncolor = {}\nattenuation = {}\n\n",
        v(position),
        v(color),
        v(attenuation)
    )
}

/// A spot light at `position` pointing along `direction` with half-angles `inner` < `outer`
/// (degrees), inverse-square, and `range` if given.
pub fn spot(
    name: &str,
    position: [f32; 3],
    direction: [f32; 3],
    intensity: f32,
    (inner, outer): (f32, f32),
    range: Option<f32>,
) -> String {
    let range = range.map_or(String::new(), |r| format!("range = {r:?}\n"));
    format!(
        "[[light]]\nname = \"{name}\"\ntype = \"spot\"\nposition = {}\ndirection = {}\nintensity = {intensity:?}\ninner_cone = {inner:?}\nouter_cone = {outer:?}\n{range}\n",
        v(position),
        v(direction)
    )
}

pub fn directional(name: &str, direction: [f32; 3], irradiance: f32, color: [f32; 3]) -> String {
    format!(
        "[[light]]\nname = \"{name}\"\ntype = \"directional\"\ndirection = {}\nirradiance = {irradiance:?}\ncolor = {}\n\n",
        v(direction),
        v(color)
    )
}

pub fn ambient(color: [f32; 3]) -> String {
    format!("[ambient]\ncolor = {}\n\n", v(color))
}

/// Parses a scene (meshes relative to `base`) and panics with the error on failure.
pub fn scene_in(text: &str, base: &std::path::Path) -> Scene {
    Scene::from_toml(text, "test.toml", base).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

pub fn scene(text: &str) -> Scene {
    scene_in(text, std::path::Path::new("."))
}

/// `direct`'s image of the scene's own lighting.
pub fn direct(scene: &Scene) -> relight::Image {
    relight::render_direct(scene, &Plan::new(scene), &scene.rig(), &NoProgress).unwrap()
}

pub fn basis(scene: &Scene) -> BasisSet {
    render_basis(scene, &Plan::new(scene), &NoProgress).unwrap()
}

/// u = 2⁻²⁴, the unit roundoff of f32 (round to nearest).
pub const U: f64 = 1.0 / 16_777_216.0;

/// A small two-sphere scene (Lambert and Phong on a ground plane) lit by a point light `key`
/// and a directional `sun`; the caller appends ambient or environment tables.
pub fn two_spheres(width: u32, height: u32, spp: u32) -> String {
    two_spheres_scaled(width, height, spp, 1.0)
}

/// [`two_spheres`] with both lights' intensities multiplied by `s`.
pub fn two_spheres_scaled(width: u32, height: u32, spp: u32, s: f32) -> String {
    header(
        width,
        height,
        spp,
        "sobol",
        [0.0, 1.0, 5.0],
        [0.0, 0.0, 0.0],
    ) + &lambert("m", [0.7, 0.6, 0.5])
        + &phong("p", [0.3, 0.1, 0.1], [0.5, 0.5, 0.5], 40.0)
        + &sphere([-0.6, 0.0, 0.0], 0.7, "m")
        + &sphere([0.8, 0.0, 0.3], 0.5, "p")
        + &ground(-0.7, "m")
        + &point(
            "key",
            [2.0, 3.0, 2.0],
            30.0 * s,
            [1.0, 0.9, 0.8],
            [0.0, 0.0, 1.0],
        )
        + &directional("sun", [-1.0, -1.0, -1.0], 2.0 * s, [1.0, 1.0, 0.9])
}

/// Lambert and Phong spheres on a ground, two lights and ambient (if `lights`) and an inline SH
/// environment of order `sh_order` with shadows, 48×36 at 4 spp: at order 3 with lights,
/// 2 + 1 + 16 = 19 terms (`tests/compress.rs`; `benches/compress.rs` enlarges it).
pub fn sh_scene_text(sh_order: u32, lights: bool) -> String {
    let mut text = header(48, 36, 4, "sobol", [0.0, 1.5, 6.0], [0.0, 0.0, 0.0])
        .replace("spp =", &format!("sh_order = {sh_order}\nspp ="))
        + &lambert("chalk", [0.8, 0.75, 0.7])
        + &phong("plastic", [0.4, 0.1, 0.08], [0.4, 0.4, 0.4], 30.0)
        + &sphere([-0.9, 0.0, 0.0], 0.8, "chalk")
        + &sphere([0.9, -0.2, 0.5], 0.6, "plastic")
        + &ground(-0.8, "chalk");
    if lights {
        text += &point(
            "key",
            [2.0, 3.0, 2.0],
            20.0,
            [1.0, 0.9, 0.8],
            [0.0, 0.0, 1.0],
        );
        text += &directional("sun", [-0.5, -1.0, -0.4], 1.5, [1.0, 0.95, 0.85]);
        text += &ambient([0.03, 0.04, 0.05]);
    }
    let count = (sh_order + 1) * (sh_order + 1);
    let sh: Vec<String> = (0..count)
        .map(|i| {
            let l = (i as f32).sqrt().floor();
            let a = 0.6f32.powf(l) * if i % 2 == 0 { 1.0 } else { -0.5 };
            v([a, 0.9 * a, 0.8 * a + 0.05 * (i % 3) as f32])
        })
        .collect();
    text + &format!("[environment]\nsh = [{}]\nshadows = true\n", sh.join(", "))
}

/// `bytes`, an OpenEXR file of one scanline part in `blocks` blocks of 16 lines, with the
/// second block's first line (16) made 0: that block then comes twice and the one at line 16
/// never. (The offset table is where the first offset points just past the table itself.)
pub fn second_block_made_first(bytes: &[u8], blocks: usize) -> Vec<u8> {
    let mut bytes = bytes.to_vec();
    let table_len = 8 * blocks;
    let u64_at = |b: &[u8], i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap()) as usize;
    let table = (8..bytes.len() - table_len)
        .find(|&i| u64_at(&bytes, i) == i + table_len)
        .expect("the offset table");
    let second = u64_at(&bytes, table + 8);
    let y = i32::from_le_bytes(bytes[second..second + 4].try_into().unwrap());
    assert_eq!(
        y, 16,
        "a single-part scanline chunk starts with its first line"
    );
    bytes[second..second + 4].copy_from_slice(&0i32.to_le_bytes());
    bytes
}

pub mod server;
pub mod webdriver;

/// Relights `basis` (of `scene`) with the lighting file text `lighting` and renders the same
/// lighting with `direct`; asserts every value agrees within the rounding bound of
/// `tests/linearity.rs`, (K + 3)·u·Σ_k |w_k B_k|, and returns how many values are lit (> 0).
pub fn assert_relit_equals_direct(scene: &Scene, basis: &BasisSet, lighting: &str) -> usize {
    let lighting = relight::Lighting::from_toml(lighting, "l.toml").unwrap();
    let rig = lighting.apply(&basis.rig).unwrap();
    let relit = basis.relight_rig(&rig).unwrap();
    let plan = Plan::new(scene);
    let direct = relight::render_direct(scene, &plan, &rig, &NoProgress).unwrap();
    let weights = rig.weights(&basis.terms);
    let k = weights.len() as f64;
    let mut lit = 0;
    for ((y, x, c), &d) in direct.data.indexed_iter() {
        let bound: f64 = (0..basis.terms.len())
            .map(|t| (weights[t][c] as f64 * basis.term_image(t)[[y, x, c]] as f64).abs())
            .sum::<f64>()
            * (k + 3.0)
            * U;
        let r = relit.data[[y, x, c]] as f64;
        assert!(
            (r - d as f64).abs() <= bound,
            "({x}, {y}, {c}): relit {r} vs direct {d} (bound {bound})"
        );
        lit += usize::from(d > 0.0);
    }
    lit
}
