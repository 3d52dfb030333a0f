//! Map files: the real maps, orientation through both formats, and one clear error per problem.

use super::*;
use relight::environment::{direction_of, save_map};

/// The direction of texel (i, j) written out from docs/format.md, independently of the crate.
fn format_direction(width: usize, height: usize, i: usize, j: usize) -> Vec3 {
    let (u, v) = (
        (i as f64 + 0.5) / width as f64,
        (j as f64 + 0.5) / height as f64,
    );
    let (phi, theta) = (2.0 * std::f64::consts::PI * u, std::f64::consts::PI * v);
    DVec3::new(
        phi.sin() * theta.sin(),
        theta.cos(),
        -phi.cos() * theta.sin(),
    )
    .as_vec3()
}

/// A direction encoded as a non-negative colour, and back.
fn encode(d: Vec3) -> Vec3 {
    (d + Vec3::ONE) * 0.5
}
fn decode(c: Vec3) -> Vec3 {
    c * 2.0 - Vec3::ONE
}

/// (max channel value, texel-count mean of the channel mean, solid-angle mean of it).
fn statistics(map: &LatLong) -> (f32, f64, f64) {
    let max = map.data.iter().map(|v| v.max_element()).fold(0.0, f32::max);
    let count_mean = map
        .data
        .iter()
        .map(|v| v.as_dvec3().element_sum() / 3.0)
        .sum::<f64>()
        / map.data.len() as f64;
    let solid_angle_mean = power(map).element_sum() / 3.0 / (4.0 * std::f64::consts::PI);
    (max, count_mean, solid_angle_mean)
}

#[test]
fn real_maps_load_with_the_figures_of_their_readme() {
    // The README's max is the largest channel value and its mean the texel-count mean of the
    // channel mean (city: 1.0275 by texel count, 0.9308 by solid angle: the README rounds the
    // former). Its figures have 3 significant figures, so they hold to half a unit of the last
    // digit: 0.5 % of the max (exact for city's 35456, an f16 value) and ±0.005 of the mean.
    let readme = [
        ("city", 35456.0, 1.03),
        ("courtyard", 54.8, 0.56),
        ("forest", 1437.0, 0.80),
        ("studio", 616.0, 0.55),
    ];
    for (name, max_readme, mean_readme) in readme {
        let map = load_map(&real_map(name)).unwrap();
        assert_eq!((map.width, map.height), (1024, 512), "{name}");
        let (max, count_mean, solid_angle_mean) = statistics(&map);
        eprintln!("{name}: max {max}, mean by texel count {count_mean:.4}, by solid angle {solid_angle_mean:.4}");
        assert!(
            (max / max_readme - 1.0).abs() <= 5e-3,
            "{name}: max {max} vs README {max_readme}"
        );
        assert!(
            (count_mean - mean_readme).abs() <= 5e-3 + 1e-9,
            "{name}: mean {count_mean} vs README {mean_readme}"
        );
        assert!(
            map.data
                .iter()
                .all(|v| v.is_finite() && v.min_element() >= 0.0),
            "{name}"
        );
    }
    let city = load_map(&real_map("city")).unwrap();
    assert_eq!(
        statistics(&city).0,
        35456.0,
        "city's sun is the f16 value 35456"
    );
    // Orientation of a real map: the file's top row is +y, so the sun is in the upper half.
    let brightest = (0..city.data.len())
        .max_by(|&a, &b| luminance(city.data[a]).total_cmp(&luminance(city.data[b])))
        .unwrap();
    assert!(
        brightest / city.width < city.height / 2,
        "sun at row {}",
        brightest / city.width
    );
}

#[test]
fn exr_orientation_matches_the_format_and_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let (width, height) = (64, 32);
    // Written by `exr` directly: line y = 0 is the first in the file, the top of the map.
    let written = dir.path().join("directions.exr");
    write_exr(&written, width, height, |i, j| {
        encode(format_direction(width, height, i, j)).to_array()
    });
    let map = load_map(&written).unwrap();
    for (i, j) in [(0, 0), (16, 16), (32, 16), (48, 16), (63, 31), (5, 27)] {
        let d = format_direction(width, height, i, j);
        // f32 encode/decode of a unit vector: (d+1)/2·2−1 rounds by ≤ 2 ulp of 1 ≈ 2.4e-7.
        assert!(
            (decode(map.lookup(d)) - d).length() < 1e-6,
            "texel ({i}, {j})"
        );
        assert!((LatLong::texel_direction(width, height, i, j) - d).length() < 1e-6);
    }
    // The format's named directions: u = 0 faces −z, u = ¼ faces +x, the top row faces +y.
    for (u, v, expected) in [
        (0.0, 0.5, -Vec3::Z),
        (0.25, 0.5, Vec3::X),
        (0.5, 0.5, Vec3::Z),
        (0.75, 0.5, -Vec3::X),
        (0.5, 0.0, Vec3::Y),
    ] {
        let d = direction_of(u, v);
        assert!((d - expected).length() < 1e-6);
        // The nearest texel is half a texel away at most: 2π/64 · √2/2 ≈ 0.07 rad.
        assert!(
            (decode(map.lookup(d)) - expected).length() < 0.08,
            "{expected}"
        );
    }
    // save_map → load_map is exact (f32, lossless ZIP).
    let saved = dir.path().join("saved.exr");
    save_map(&map, &saved).unwrap();
    assert_eq!(load_map(&saved).unwrap(), map);
}

#[test]
fn hdr_loads_with_the_same_orientation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("directions.hdr");
    let (width, height) = (32, 16);
    let pixels: Vec<image::Rgb<f32>> = (0..width * height)
        .map(|k| {
            image::Rgb(encode(format_direction(width, height, k % width, k / width)).to_array())
        })
        .collect();
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    image::codecs::hdr::HdrEncoder::new(file)
        .encode(&pixels, width, height)
        .unwrap();
    let map = load_map(&path).unwrap();
    assert_eq!((map.width, map.height), (width, height));
    for j in 0..height {
        for i in 0..width {
            let (got, want) = (map.data[j * width + i], pixels[j * width + i].0);
            // RGBE keeps 8 mantissa bits of the largest channel (≤ 1 here): error < 2⁻⁷.
            assert!(
                (got - Vec3::from(want)).abs().max_element() < 1.0 / 128.0,
                "({i}, {j}): {got} vs {want:?}"
            );
        }
    }
}

#[test]
fn dwaa_and_piz_are_readable() {
    use exr::prelude::{Blocks, Compression, Encoding, LineOrder};
    let dir = tempfile::tempdir().unwrap();
    for compression in [
        Compression::PIZ,
        Compression::DWAA(None),
        Compression::DWAB(None),
    ] {
        let path = dir.path().join("c.exr");
        let encoding = Encoding {
            compression,
            blocks: Blocks::ScanLines,
            line_order: LineOrder::Increasing,
        };
        write_exr_with(&path, 64, 32, encoding, |i, j| {
            [0.5 + 0.01 * i as f32, 0.25, 0.1 * j as f32]
        });
        let map = load_map(&path).unwrap_or_else(|e| panic!("{compression:?}: {e}"));
        // DWA is lossy (DCT, quantised to f16 at its default level 45); PIZ is exact.
        let worst = (0..64 * 32)
            .map(|k| {
                (map.data[k] - Vec3::new(0.5 + 0.01 * (k % 64) as f32, 0.25, 0.1 * (k / 64) as f32))
                    .abs()
                    .max_element()
            })
            .fold(0.0, f32::max);
        eprintln!("{compression:?}: worst error {worst}");
        assert!(worst < 0.05, "{compression:?}: worst error {worst}");
    }
}

#[test]
fn the_small_courtyard_is_the_full_one_downsampled() {
    let small = load_map(&repo_courtyard()).unwrap();
    assert_eq!((small.width, small.height), (256, 128));
    let full = load_map(&real_map("courtyard")).unwrap();
    // Bit-exact: it was made by `downsampled(4)` of this file and saved as f32 (scenes/env/README.md),
    // and both steps are deterministic.
    assert_eq!(small, full.downsampled(4));
    // Downsampling keeps Σ L·ΔΩ: the f32 means round by ≤ 2⁻²⁴ relative each.
    let (a, b) = (power(&small), power(&full));
    assert!(((a - b) / b).abs().max_element() < 1e-6, "{a} vs {b}");
}
