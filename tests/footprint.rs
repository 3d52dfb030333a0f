//! The direction term's footprint: the map averaged over each pixel's square of escaping
//! directions, so that a sun smaller than a pixel counts by the share of the pixel it covers,
//! as `direct` (which looks the map up at every sample) counts it.

mod common;
use common::*;
use glam::Vec3;
use relight::environment::{save_map, LatLong};
use relight::{render_direct, BasisSet, NoProgress, Plan, Scene};

/// A sky of radiance 1 with a "sun" of radiance `SUN` in one texel, 1440×720 (¼° texels).
const SUN: f32 = 1000.0;

fn sun_map() -> LatLong {
    let mut map = LatLong::constant(1440, 720, Vec3::ONE);
    // Just off the camera's axis (+x: u = ¼, the horizon: v = ½), straddling pixels.
    let (i, j) = (361, 359);
    map.data[j * map.width + i] = Vec3::splat(SUN);
    map
}

/// A camera at the origin looking along +x at the horizon, 16×16 pixels over 4° (each pixel
/// ¼°: one texel), nothing in the scene but the map.
fn sky_scene(dir: &std::path::Path, spp: u32) -> Scene {
    let path = dir.join("sun.exr");
    save_map(&sun_map(), &path).unwrap();
    let text = header(16, 16, spp, "sobol", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
        .replace("fov_y = 40.0", "fov_y = 7.0")
        .replace("spp =", "sh_order = 1\nspp =")
        + &format!("[environment]\nfile = {:?}\n", path.display().to_string());
    scene_in(&text, dir)
}

fn background(basis: &BasisSet) -> relight::Image {
    let mut image = relight::Image::new(basis.meta.width, basis.meta.height);
    basis.add_background(&basis.rig, &mut image).unwrap();
    image
}

/// Direct's reference: the same scene at 4096 spp (Sobol), which looks the map up at every
/// sample: its QMC error on the sun's share is under 0.5%.
fn reference(scene: &Scene) -> relight::Image {
    let mut s = scene.clone();
    s.render.spp = 4096;
    render_direct(&s, &Plan::new(&s), &s.rig(), &NoProgress).unwrap()
}

/// Pixels are 7/16° wide, texels ¼°: the sun texel covers 0.245 of pixel (8, 7) and 0.082 of
/// its neighbour (9, 7). The averaged background shows those shares as `direct` does; the
/// mean direction alone (the direction term before footprints) misses the sun in both.
/// Tolerance, 5% of the sun's part of the pixel: the footprint's half-width comes from the RMS
/// of 64 Sobol samples, within 1/64 of the square's in RMS² (0.8% in the half-width), which
/// moves an edge of the square by 0.0018°, 2.8% of the 0.0625°-wide overlap at (9, 7); plus
/// `direct`'s 0.5%.
#[test]
fn a_sun_inside_a_pixel_counts_by_the_share_it_covers() {
    let dir = tempfile::tempdir().unwrap();
    let scene = sky_scene(dir.path(), 64);
    let basis = basis(&scene);
    let averaged = background(&basis);
    let direct = reference(&scene);
    let mut point = basis.clone();
    point.background.as_mut().unwrap().footprint = None;
    let point = background(&point);
    for (x, y, share) in [(8, 7, 0.245), (9, 7, 0.082)] {
        let d = direct.data[[y, x, 0]];
        assert!(
            (d - (1.0 + (SUN - 1.0) * share)).abs() < 0.03 * SUN * share,
            "direct's share at ({x}, {y}): {d}"
        );
        let a = averaged.data[[y, x, 0]];
        assert!(
            (a - d).abs() <= 0.05 * (d - 1.0),
            "({x}, {y}): averaged {a} vs direct {d}"
        );
        assert!(
            (point.data[[y, x, 0]] - d).abs() > 0.5 * (d - 1.0),
            "the mean direction alone would be right at ({x}, {y}): {}",
            point.data[[y, x, 0]]
        );
    }
    // Everywhere else the sky: exactly 1 (weights summing to 1, one texel value).
    for ((y, x, _), &v) in averaged.data.indexed_iter() {
        if (x, y) != (8, 7) && (x, y) != (9, 7) {
            assert_eq!(v, 1.0, "({x}, {y})");
        }
    }
}

/// At 1 spp the footprint is zero and the background is the map at the mean direction, bit
/// for bit as before footprints.
#[test]
fn one_sample_per_pixel_looks_the_map_up_at_its_direction() {
    let dir = tempfile::tempdir().unwrap();
    let basis = basis(&sky_scene(dir.path(), 1));
    let b = basis.background.as_ref().unwrap();
    assert!(b.footprint.as_ref().unwrap().iter().all(|&f| f == 0.0));
    let image = background(&basis);
    let env = basis.rig.environment.as_ref().unwrap();
    for ((y, x, c), &v) in image.data.indexed_iter() {
        let d = Vec3::new(
            b.directions[[y, x, 0]],
            b.directions[[y, x, 1]],
            b.directions[[y, x, 2]],
        );
        assert_eq!(
            v.to_bits(),
            (b.throughput[[y, x, c]] * env.radiance(d)[c]).to_bits()
        );
    }
}

/// Linear in the map: scaling by 2ᵏ is bit-exact (the average is taken before the scale), and
/// two maps superpose within rounding: each average is an f64 sum rounded once to f32 (u·|B|),
/// times the throughput (u) and added to the image (u), so
/// `|B(L₁ + L₂) − B(L₁) − B(L₂)| ≤ 4u·(B(L₁) + B(L₂))` for non-negative maps.
#[test]
fn the_averaged_background_is_linear_in_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let basis = basis(&sky_scene(dir.path(), 16));
    let mut rig = basis.rig.clone();
    let one = background(&basis);
    rig.environment.as_mut().unwrap().scale = 2f32.powi(-7);
    let mut scaled = relight::Image::new(16, 16);
    basis.add_background(&rig, &mut scaled).unwrap();
    for (a, b) in one.as_slice().iter().zip(scaled.as_slice()) {
        assert_eq!((a * 2f32.powi(-7)).to_bits(), b.to_bits());
    }
    let gradient = LatLong::from_fn(1440, 720, |d| Vec3::new(1.0 + d.x, 2.0 + d.y * d.z, 0.5));
    let sum = LatLong {
        data: sun_map()
            .data
            .iter()
            .zip(&gradient.data)
            .map(|(a, b)| *a + *b)
            .collect(),
        ..gradient.clone()
    };
    let with = |map: LatLong| {
        let mut rig = basis.rig.clone();
        rig.environment.as_mut().unwrap().map = Some(std::sync::Arc::new(map));
        let mut image = relight::Image::new(16, 16);
        basis.add_background(&rig, &mut image).unwrap();
        image
    };
    let (both, second) = (with(sum), with(gradient));
    let u = f32::EPSILON / 2.0;
    for ((s, a), b) in both
        .as_slice()
        .iter()
        .zip(one.as_slice())
        .zip(second.as_slice())
    {
        assert!((s - a - b).abs() <= 4.0 * u * (a + b), "{s} vs {a} + {b}");
    }
}
