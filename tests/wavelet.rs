//! The wavelet environment basis (`[environment] basis = "wavelet"`): closed forms (the white
//! furnace, one cube texel as a small area light, a linear sky under any rotation), linearity
//! (2ᵏ exact, superposition within its rounding bound, disabled = omitted), a cube rotation
//! reproducing a pre-rotated map exactly, convergence to `direct` as the cube grows, the file,
//! shards, `auto` and bad input.

mod common;
use common::*;
use glam::{Mat3, Vec3};
use relight::basis::{Entries, WaveletTransport};
use relight::environment::{haar, save_map, Cube, LatLong};
use relight::lighting::CubeLight;
use relight::{BasisSet, Image, NoProgress, Plan, Precision, Scene};
use std::path::Path;

/// A fresh folder for this test's maps and files, removed when it is dropped.
fn folder(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("relight-wavelet-{name}-"))
        .tempdir()
        .unwrap()
}

/// Writes `map` as `name` in `dir`.
fn write_map(dir: &Path, name: &str, map: &LatLong) {
    save_map(map, &dir.join(name)).unwrap();
}

/// `[environment]` from map `file` in the wavelet basis with `extra` keys.
fn wavelet_env(file: &str, extra: &str) -> String {
    format!(
        "[environment]\nfile = \"{file}\"\nbasis = \"wavelet\"\nwavelet_threshold = 0.0\n{extra}\n"
    )
}

/// A white Lambertian sphere seen from the front, `w × h`.
fn sphere_scene(dir: &Path, w: u32, h: u32, spp: u32, env: &str) -> Scene {
    let text = header(w, h, spp, "sobol", [0.0, 0.0, 4.0], [0.0; 3])
        + &lambert("m", [1.0; 3])
        + &sphere([0.0; 3], 1.0, "m")
        + env;
    scene_in(&text, dir)
}

/// The pixels whose every sample hits a surface.
fn covered(basis: &BasisSet) -> Vec<usize> {
    let t = basis
        .background
        .as_ref()
        .unwrap()
        .throughput
        .as_slice()
        .unwrap();
    (0..t.len() / 3)
        .filter(|&p| t[3 * p..3 * p + 3] == [0.0; 3])
        .collect()
}

/// The wavelet part alone of pixel values under a light vector given per texel (RGB).
fn relit_texels(basis: &BasisSet, texels: &[[f64; 3]]) -> Vec<f32> {
    let w = basis.wavelet.as_ref().unwrap();
    let mut v = texels.to_vec();
    haar::forward(&mut v, w.settings.size, &mut Vec::new());
    let light: Vec<[f32; 4]> = v
        .iter()
        .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32, 0.0])
        .collect();
    let mut out = vec![0.0f32; (basis.meta.width * basis.meta.height * 3) as usize];
    w.add_into(
        Entries::F32(&w.entries),
        &light,
        basis.meta.width as usize,
        &mut out,
    );
    out
}

/// Mean and standard deviation.
fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// White furnace: radiance 1 from every texel on a white Lambertian sphere gives 1. Each
/// pixel's estimate of `∫ cos/π dω` is unbiased per texel; its error is the jitter noise of
/// `∫_texel cos`, at most the cosine's change across a texel (its angular width, ≤ π/2N at
/// N = 8: 0.2) times `Ω_t/π` per texel and sample, so over the hemisphere's texels (Σ Ω_t² ≤
/// 2π · max Ω_t ≈ 0.2) and 16 samples its standard deviation is below 0.2/π · √0.2 / 4 ≈
/// 0.007. The mean over pixels (independent seeds) is within 4 standard errors of 1.
#[test]
fn white_furnace() {
    let tmp = folder("furnace");
    let dir = tmp.path();
    write_map(dir, "white.exr", &LatLong::constant(256, 128, Vec3::ONE));
    let scene = sphere_scene(dir, 24, 18, 16, &wavelet_env("white.exr", "cube_size = 8"));
    let basis = basis(&scene);
    let relit = relit_texels(&basis, &vec![[1.0; 3]; 6 * 64]);
    let pixels = covered(&basis);
    assert!(pixels.len() > 80, "{} covered pixels", pixels.len());
    let values: Vec<f64> = pixels.iter().map(|&p| relit[3 * p] as f64).collect();
    let (mean, std) = mean_std(&values);
    assert!(std < 0.01, "noise {std}");
    assert!(
        (mean - 1.0).abs() < 4.0 * std / (values.len() as f64).sqrt() + 1e-6,
        "mean {mean} ± {std}"
    );
    // Through the map (splat, Haar, relight) a constant map's texel averages are 1 only to
    // within where the splat puts each map texel's power: pixel p differs from the unit light
    // by Σ_t T_t (L̄_t − 1) (T the row back in texels, L̄ the splat's averages), so by at most
    // Σ_t |T_t| |L̄_t − 1| (the triangle inequality), plus f32 rounding (1e-5 of a value ≤ 1).
    let image = basis.relight_rig(&basis.rig).unwrap();
    let cube = Cube::new(8);
    let mut averages = vec![Vec3::ZERO; cube.texels()];
    let map = basis.rig.environment.as_ref().unwrap().map.clone().unwrap();
    relight::environment::MapSplat::new(map.width, map.height, cube).splat_into(
        &map,
        glam::Mat3::IDENTITY,
        &mut Vec::new(),
        &mut averages,
    );
    let w = basis.wavelet.as_ref().unwrap();
    for &p in &pixels {
        let mut row = vec![[0.0f64; 3]; cube.texels()];
        for e in &w.entries[w.row(p)] {
            row[relight::basis::index(e) as usize] = [0, 1, 2].map(|c| e[c] as f64);
        }
        haar::inverse(&mut row, 8, &mut Vec::new());
        for c in 0..3 {
            let bound: f64 = row
                .iter()
                .zip(&averages)
                .map(|(t, l)| t[c].abs() * (l[c] as f64 - 1.0).abs())
                .sum::<f64>()
                + 1e-5;
            let diff = (image.as_slice()[3 * p + c] - relit[3 * p + c]).abs() as f64;
            assert!(
                diff <= bound,
                "pixel {p} channel {c}: through the map {diff} > {bound}"
            );
        }
    }
}

/// The solid-angle integral `∫ ω dω` over the spherical polygon with unit vertices `v`
/// (Lambert's formula: ½ Σ θ_i · unit(v_i × v_{i+1})).
fn vector_irradiance(v: &[Vec3]) -> glam::DVec3 {
    let mut sum = glam::DVec3::ZERO;
    for i in 0..v.len() {
        let (a, b) = (v[i].as_dvec3(), v[(i + 1) % v.len()].as_dvec3());
        let c = a.cross(b);
        sum += c.normalize() * a.dot(b).clamp(-1.0, 1.0).acos();
    }
    sum * 0.5
}

/// One bright cube texel is a small area light: a white Lambertian floor facing +y under texel
/// t alone (radiance 1) has radiance `n · ∫_t ω dω / π` (Lambert's vector irradiance of the
/// texel's spherical quad). The estimate is unbiased: over the covered pixels (independent
/// seeds) its mean is within 4 standard errors. Its noise is that of the cosine (times the
/// Jacobian) at a uniform point of the texel: a single point errs by at most the integrand's
/// range over the texel, so with 16 samples per pixel the relative standard deviation is at
/// most range/(mean · √12 · √16) (uniform jitter; the sequence's stratification only lowers it).
#[test]
fn one_texel_is_a_small_area_light() {
    let tmp = folder("texel");
    let dir = tmp.path();
    write_map(dir, "white.exr", &LatLong::constant(64, 32, Vec3::ONE));
    let text = header(12, 12, 16, "sobol", [0.0, 2.0, 0.01], [0.0; 3])
        + &lambert("m", [1.0; 3])
        + &quad([-1.0, 0.0, 1.0], [2.0, 0.0, 0.0], [0.0, 0.0, -2.0], "m")
        + &wavelet_env("white.exr", "cube_size = 8\nshadows = false");
    let scene = scene_in(&text, dir);
    let basis = basis(&scene);
    let cube = Cube::new(8);
    let pixels = covered(&basis);
    assert!(pixels.len() > 100, "{} covered pixels", pixels.len());
    for t in [
        relight::environment::Texel {
            face: 2,
            i: 3,
            j: 4,
        },
        relight::environment::Texel {
            face: 2,
            i: 6,
            j: 1,
        },
        relight::environment::Texel {
            face: 4,
            i: 2,
            j: 7,
        },
    ] {
        let mut texels = vec![[0.0; 3]; cube.texels()];
        texels[cube.index(t)] = [1.0; 3];
        let relit = relit_texels(&basis, &texels);
        let (s0, t0, e) = cube.corner(t);
        let corner = |a: f64, b: f64| Cube::direction(t.face, a, b).as_vec3();
        let quad = [
            corner(s0, t0),
            corner(s0 + e, t0),
            corner(s0 + e, t0 + e),
            corner(s0, t0 + e),
        ];
        let expected = vector_irradiance(&quad).y.abs() / std::f64::consts::PI;
        // The integrand cos θ · J(s, t) over the texel, on a fine grid: its range.
        let values: Vec<f64> = (0..=16 * 16)
            .map(|k| {
                let (a, b) = (
                    s0 + e * (k % 17) as f64 / 16.0,
                    t0 + e * (k / 17) as f64 / 16.0,
                );
                Cube::direction(t.face, a, b).y * Cube::jacobian(a, b)
            })
            .collect();
        let (lo, hi) = values
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
        let mean_integrand = values.iter().sum::<f64>() / values.len() as f64;
        let bound = (hi - lo) / mean_integrand / 12f64.sqrt() / 4.0;
        let relative: Vec<f64> = pixels
            .iter()
            .map(|&p| relit[3 * p] as f64 / expected)
            .collect();
        let (mean, std) = mean_std(&relative);
        assert!(
            std <= bound,
            "texel {t:?}: relative noise {std} above {bound}"
        );
        let standard_error = std / (relative.len() as f64).sqrt();
        assert!(
            (mean - 1.0).abs() < 4.0 * standard_error + 1e-6,
            "texel {t:?}: mean {mean} ± {standard_error}"
        );
    }
}

/// A linear sky `L(ω) = a + b·ω` on a white Lambertian sphere has radiance
/// `a + (2/3) (R b)·n` under any rotation R (the clamped cosine's first two bands). The relit
/// image meets it to the cube's quadrature (texel averages of a linear function, second order)
/// plus where the splat puts each map texel's power: at most one cube texel (π/2N ≈ 0.1 rad at
/// N = 16) from its direction, which moves the linear term by at most |b| · 0.1 · (2/3) over a
/// rim share of the power, and the per-texel jitter noise as in the furnace.
#[test]
fn a_linear_sky_under_any_rotation() {
    let tmp = folder("linear");
    let dir = tmp.path();
    let (a, b) = (1.0f32, Vec3::new(0.2, 0.5, -0.3));
    write_map(
        dir,
        "linear.exr",
        &LatLong::from_fn(256, 128, |d| Vec3::splat(a + b.dot(d))),
    );
    let scene = sphere_scene(
        dir,
        24,
        18,
        16,
        &wavelet_env("linear.exr", "cube_size = 16\nshadows = false"),
    );
    let basis = basis(&scene);
    let pixels = covered(&basis);
    let normals: Vec<Vec3> = {
        // The normal the camera ray through each pixel centre meets.
        let camera = &scene.camera;
        (0..(24 * 18))
            .map(|p| {
                let d = camera.direction((p % 24) as f32 + 0.5, (p / 24) as f32 + 0.5, 24, 18);
                let o = camera.position;
                let bq = o.dot(d);
                let t = -bq - (bq * bq - o.length_squared() + 1.0).max(0.0).sqrt();
                (o + d * t).normalize()
            })
            .collect()
    };
    for rotation in [
        Mat3::IDENTITY,
        Mat3::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 37f32.to_radians()),
        Mat3::from_rotation_y(std::f32::consts::FRAC_PI_2),
    ] {
        let mut rig = basis.rig.clone();
        rig.environment.as_mut().unwrap().rotation = rotation;
        let image = basis.relight_rig(&rig).unwrap();
        let errors: Vec<f64> = pixels
            .iter()
            .map(|&p| {
                let expected = a + 2.0 / 3.0 * (rotation * b).dot(normals[p]);
                (image.as_slice()[3 * p] - expected) as f64
            })
            .collect();
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        // Pixels straddle the normal's change across them (the centre's normal is used): a
        // pixel spans ≈ 0.05 rad of the sphere here, |b|·(2/3)·0.05 ≈ 0.02 at the worst.
        assert!(rms < 0.02, "rotation {rotation}: RMS error {rms}");
    }
}

/// Scaling the environment by 2ᵏ scales the relit image exactly; a disabled environment is
/// the basis without its wavelet transport and direction term, bit for bit.
#[test]
fn scaling_is_exact_and_disabling_omits() {
    let basis = sunny_basis("scale");
    let bits = |image: &Image| {
        image
            .as_slice()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    let base = basis.relight_rig(&basis.rig).unwrap();
    for k in [-3i32, 1, 5] {
        let mut rig = basis.rig.clone();
        let env = rig.environment.as_mut().unwrap();
        env.scale *= 2f32.powi(k);
        for l in &mut rig.lights {
            l.intensity *= 2f32.powi(k);
        }
        let scaled = basis.relight_rig(&rig).unwrap();
        let expected: Vec<u32> = base
            .as_slice()
            .iter()
            .map(|v| (v * 2f32.powi(k)).to_bits())
            .collect();
        assert_eq!(bits(&scaled), expected, "2^{k}");
    }
    let mut rig = basis.rig.clone();
    rig.environment.as_mut().unwrap().enabled = false;
    let without = BasisSet {
        background: None,
        wavelet: None,
        ..basis.clone()
    };
    assert_eq!(
        bits(&basis.relight_rig(&rig).unwrap()),
        bits(&without.relight_rig(&without.rig).unwrap())
    );
}

/// A sky with a small sun: a smooth gradient plus a disc 2000× brighter.
fn sunny_sky(w: usize, h: usize) -> LatLong {
    let sun = Vec3::new(0.4, 0.8, 0.3).normalize();
    LatLong::from_fn(w, h, |d| {
        let sky = Vec3::new(0.3, 0.5, 1.0) * (0.5 + 0.5 * d.y.max(0.0)) + Vec3::splat(0.05);
        if d.dot(sun) > 0.9985 {
            Vec3::new(2000.0, 1800.0, 1500.0)
        } else {
            sky
        }
    })
}

/// Two spheres (and two lights) under `sunny_sky(128, 64)` in the wavelet basis on a 6×8×8
/// cube, 20×15 at 4 spp, the map written in this test's folder `name`.
fn sunny_basis(name: &str) -> BasisSet {
    let tmp = folder(name);
    let dir = tmp.path();
    write_map(dir, "sky.exr", &sunny_sky(128, 64));
    let text = two_spheres(20, 15, 4) + &wavelet_env("sky.exr", "cube_size = 8");
    basis(&scene_in(&text, dir))
}

/// Two maps superpose: relit(A + B) − relit(A) − relit(B) is within the rounding bound. The
/// splat sums in f64 and rounds each texel average once, the Haar transform runs in f64 and
/// rounds each coefficient once: a light coefficient of A + B is the sum of A's and B's to
/// within 3u (|a| + |b|) (two roundings of each and one of the sum, f64 error far below).
/// Each row sums n products in f32: within γ_n Σ|v·l| for each of the three relights. So per
/// pixel the difference is at most (3γ_n + 3u) Σ_k |v_k| (|a_k| + |b_k|), γ_n = n·u/(1 − n·u).
#[test]
fn two_maps_superpose_within_the_rounding_bound() {
    let (a, b) = (
        sunny_sky(128, 64),
        LatLong::from_fn(128, 64, |d| {
            Vec3::new(0.5 + d.x.abs(), 0.2, 1.0 - 0.5 * d.z)
        }),
    );
    let sum = LatLong {
        data: a.data.iter().zip(&b.data).map(|(x, y)| *x + *y).collect(),
        ..a.clone()
    };
    let basis = sunny_basis("superpose");
    let w = basis.wavelet.as_ref().unwrap();
    let cube = w.settings.cube();
    let light = |map: &LatLong| {
        let mut env = basis.rig.environment.clone().unwrap();
        env.map = Some(std::sync::Arc::new(map.clone()));
        let mut l = CubeLight::default();
        l.compute(&env, cube);
        l.coefficients.clone()
    };
    let (la, lb, ls) = (light(&a), light(&b), light(&sum));
    let relit = |l: &[[f32; 4]]| {
        let mut out = vec![0.0f32; (basis.meta.width * basis.meta.height * 3) as usize];
        w.add_into(
            Entries::F32(&w.entries),
            l,
            basis.meta.width as usize,
            &mut out,
        );
        out
    };
    let (ra, rb, rs) = (relit(&la), relit(&lb), relit(&ls));
    let u = U;
    let mut checked = 0;
    for p in 0..ra.len() / 3 {
        let range = w.row(p);
        let n = range.len() as f64;
        let gamma = n * u / (1.0 - n * u);
        for c in 0..3 {
            let magnitude: f64 = w.entries[range.clone()]
                .iter()
                .map(|e| {
                    let i = relight::basis::index(e) as usize;
                    (e[c] as f64).abs() * ((la[i][c] as f64).abs() + (lb[i][c] as f64).abs())
                })
                .sum();
            let bound = (3.0 * gamma + 3.0 * u) * magnitude;
            let diff = (rs[3 * p + c] as f64 - ra[3 * p + c] as f64 - rb[3 * p + c] as f64).abs();
            assert!(diff <= bound, "pixel {p} channel {c}: {diff} > {bound}");
            checked += (magnitude > 0.0) as usize;
        }
    }
    assert!(checked > 300, "{checked} channels with light");
}

/// A 90° turn about y maps the cube onto itself: relighting with it is, bit for bit, relighting
/// the map turned by whole texels (columns moved by a quarter of the width), with no rotation.
#[test]
fn a_quarter_turn_is_the_turned_map_exactly() {
    let map = sunny_sky(128, 64);
    // Radiance from R·ω is the map's from ω: the turned map's texel i holds texel i + W/4
    // (R takes +z to +x, a quarter of the width).
    let turned = LatLong {
        data: (0..map.data.len())
            .map(|k| {
                let (i, j) = (k % 128, k / 128);
                map.data[j * 128 + (i + 32) % 128]
            })
            .collect(),
        ..map.clone()
    };
    let basis = sunny_basis("quarter");
    let quarter = Mat3::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let relit = |map: &LatLong, rotation: Mat3| {
        let mut rig = basis.rig.clone();
        let env = rig.environment.as_mut().unwrap();
        env.map = Some(std::sync::Arc::new(map.clone()));
        env.rotation = rotation;
        let mut out = Image::new(basis.meta.width, basis.meta.height);
        let w = basis.wavelet.as_ref().unwrap();
        basis
            .add_wavelet(
                &rig,
                Entries::F32(&w.entries),
                &mut CubeLight::default(),
                &mut out,
            )
            .unwrap();
        out.as_slice()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    let (by_rotation, by_map) = (relit(&map, quarter), relit(&turned, Mat3::IDENTITY));
    assert!(by_rotation.iter().any(|&b| b != 0));
    // Which way is which: the turned map, itself turned back, is the map.
    assert_eq!(by_rotation, by_map);
    assert_ne!(
        relit(&map, Mat3::IDENTITY),
        by_map,
        "the turn changes the image"
    );
}

/// Against `direct` with the same map (a sun 2000× the sky, shadows): the relit image's error
/// falls as the cube grows. Prints the errors and the slope (log error per log N).
#[test]
fn converges_to_direct_as_the_cube_grows() {
    let tmp = folder("converge");
    let dir = tmp.path();
    write_map(dir, "sky.exr", &sunny_sky(256, 128));
    let scene = |n: usize, spp: u32| {
        let text = header(24, 18, spp, "sobol", [0.0, 1.5, 4.0], [0.0, 0.0, 0.0])
            + &lambert("m", [0.8; 3])
            + &sphere([0.0, 0.0, 0.0], 0.7, "m")
            + &ground(-0.7, "m")
            + &wavelet_env("sky.exr", &format!("cube_size = {n}\nwavelet_samples = 16"));
        scene_in(&text, dir)
    };
    let reference_scene = scene(4, 1024);
    let reference = direct(&reference_scene);
    let mut errors = Vec::new();
    for n in [2, 4, 8, 16] {
        let basis = basis(&scene(n, 16));
        let image = basis.relight_rig(&basis.rig).unwrap();
        let (mut num, mut den) = (0.0, 0.0);
        for (x, y) in image.as_slice().iter().zip(reference.as_slice()) {
            num += ((x - y) as f64).powi(2);
            den += (*y as f64).powi(2);
        }
        errors.push((n as f64, (num / den).sqrt()));
    }
    let slope = (errors[3].1 / errors[1].1).ln() / 4f64.ln();
    println!("relative RMSE by N: {errors:?}, slope {slope:.2} from N = 4 to 16");
    for w in errors.windows(2) {
        assert!(
            w[1].1 < w[0].1,
            "the error must fall as N grows: {errors:?}"
        );
    }
    assert!(errors[3].1 < 0.5 * errors[1].1, "{errors:?}");
}

/// The file keeps the transport (f32 bit for bit; f16 values rounded once) and the relit image;
/// shards merge to the single render bit for bit.
#[test]
fn file_and_shards() {
    let tmp = folder("file");
    let dir = tmp.path();
    write_map(dir, "sky.exr", &sunny_sky(128, 64));
    let text = two_spheres(40, 30, 2)
        + "[environment]\nfile = \"sky.exr\"\nbasis = \"wavelet\"\ncube_size = 8\nwavelet_threshold = 0.02\n";
    let scene = scene_in(&text, dir);
    let whole = basis(&scene);
    let path = dir.join("basis.exr");
    whole.save(&path, Precision::F32).unwrap();
    let back = BasisSet::load(&path).unwrap();
    assert_eq!(back.wavelet, whole.wavelet);
    assert_eq!(back.terms, whole.terms);
    let image = whole.relight_rig(&whole.rig).unwrap();
    assert_eq!(
        back.relight_rig(&back.rig).unwrap().as_slice(),
        image.as_slice()
    );
    whole.save(&path, Precision::F16).unwrap();
    let half = BasisSet::load(&path).unwrap();
    let (a, b): (&WaveletTransport, &WaveletTransport) = (
        half.wavelet.as_ref().unwrap(),
        whole.wavelet.as_ref().unwrap(),
    );
    assert_eq!(a.rows, b.rows);
    for (x, y) in a.entries.iter().zip(&b.entries) {
        assert_eq!(x[3].to_bits(), y[3].to_bits());
        for c in 0..3 {
            assert_eq!(x[c], half::f16::from_f32(y[c]).to_f32());
        }
    }
    // Shards: 3 parts, merged in reverse order.
    let parts: Vec<BasisSet> = (0..3)
        .map(|i| {
            let options = relight::render::RenderOptions {
                shard: Some(relight::basis::Shard { index: i, count: 3 }),
                checkpoints: None,
            };
            relight::render::render_basis_with(&scene, &Plan::new(&scene), &options, &NoProgress)
                .unwrap()
                .0
        })
        .collect();
    let mut merger = relight::basis::Merger::new("part2", parts[2].clone()).unwrap();
    merger.add("part1", parts[1].clone()).unwrap();
    merger.add("part0", parts[0].clone()).unwrap();
    let merged = merger.finish().unwrap();
    assert_eq!(merged.wavelet, whole.wavelet);
    assert_eq!(merged.data, whole.data);
    // The f16 relighter reads the 8-byte records: within f16's rounding of each value.
    let relighter = relight::relight::Relighter::new(&whole, Precision::F16).unwrap();
    let mut fast = Image::new(whole.meta.width, whole.meta.height);
    relighter.relight_rig_into(&whole.rig, &mut fast).unwrap();
    let peak = image.as_slice().iter().fold(0f32, |m, v| m.max(v.abs()));
    for (x, y) in fast.as_slice().iter().zip(image.as_slice()) {
        // Each value rounds by ≤ 2⁻¹¹ relative; a row's terms have mixed signs, so the bound
        // is 2⁻¹¹ of Σ|v·l|, which the peak pixel value (all rows are non-negative sums of
        // like-signed light) bounds to within a factor the sun's dominance makes ≈ 1; 2⁻⁸ of
        // the peak leaves that factor 8.
        assert!((x - y).abs() <= peak / 256.0, "{x} against {y}");
    }
}

/// `basis = "auto"` takes the wavelet basis for a map with a sun and SH for a smooth one, and
/// says why; bad settings are one-line errors naming the key.
#[test]
fn auto_and_bad_input() {
    let tmp = folder("auto");
    let dir = tmp.path();
    write_map(dir, "sunny.exr", &sunny_sky(256, 128));
    write_map(
        dir,
        "smooth.exr",
        &LatLong::from_fn(256, 128, |d| Vec3::splat(1.0 + 0.5 * d.y)),
    );
    let auto = |file: &str| {
        let text =
            two_spheres(8, 6, 1) + &format!("[environment]\nfile = \"{file}\"\nbasis = \"auto\"\n");
        let scene = scene_in(&text, dir);
        scene.environment_basis()
    };
    let (sunny, why) = auto("sunny.exr");
    assert!(sunny.is_some() && why.contains("brightest 0.1%"), "{why}");
    let (smooth, why) = auto("smooth.exr");
    assert!(
        smooth.is_none() && why.contains("smooth enough for SH"),
        "{why}"
    );
    for (extra, key) in [
        ("basis = \"haar\"", "environment.basis"),
        (
            "basis = \"wavelet\"\ncube_size = 12",
            "environment.cube_size",
        ),
        (
            "basis = \"wavelet\"\ncube_size = 256",
            "environment.cube_size",
        ),
        (
            "basis = \"wavelet\"\nwavelet_threshold = 2.0",
            "environment.wavelet_threshold",
        ),
        (
            "basis = \"wavelet\"\ncube_size = 4\nwavelet_kept = 97",
            "environment.wavelet_kept",
        ),
        (
            "basis = \"wavelet\"\nwavelet_samples = 0",
            "environment.wavelet_samples",
        ),
    ] {
        let text =
            two_spheres(8, 6, 1) + &format!("[environment]\nfile = \"sunny.exr\"\n{extra}\n");
        let error = Scene::from_toml(&text, "bad.toml", dir)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains(key) && !error.contains('\n'),
            "{extra}: {error}"
        );
    }
    let text =
        two_spheres(8, 6, 1) + "[environment]\nsh = [[1.0, 1.0, 1.0]]\nbasis = \"wavelet\"\n";
    let error = Scene::from_toml(&text, "bad.toml", dir)
        .unwrap_err()
        .to_string();
    assert!(error.contains("needs a map"), "{error}");
    // A lighting file cannot change the basis.
    let text = two_spheres(8, 6, 1) + &wavelet_env("sunny.exr", "cube_size = 4");
    let basis = basis(&scene_in(&text, dir));
    let error = relight::Lighting::from_toml("[environment]\ncube_size = 8\n", "l.toml")
        .and_then(|l| l.apply(&basis.rig))
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("environment.cube_size") && error.contains("re-render"),
        "{error}"
    );
}

/// What the render will hold is stated before it starts and a basis past the memory budget is
/// refused with the figure; the plan says what it renders.
#[test]
fn the_memory_bound_is_stated_and_enforced() {
    let tmp = folder("memory");
    let dir = tmp.path();
    write_map(dir, "sky.exr", &sunny_sky(64, 32));
    let text =
        two_spheres(1024, 1024, 1) + &wavelet_env("sky.exr", "cube_size = 32\nwavelet_kept = 6144");
    let scene = scene_in(&text, dir);
    let plan = Plan::new(&scene);
    let bytes = relight::render::wavelet_bytes(&scene, &plan).unwrap();
    assert_eq!(bytes, 1024 * 1024 * 4 * (1 + 4 * 6144));
    let error = relight::render_basis(&scene, &plan, &NoProgress)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("wavelet transport of up to 6144 coefficients per pixel")
            && error.contains("over the memory budget")
            && !error.contains('\n'),
        "{error}"
    );
    let shown = plan.to_string();
    assert!(
        shown.contains("wavelet transport on a 6×32×32 cube map (6144 texels"),
        "{shown}"
    );
}

/// An environment turntable over a wavelet basis: every frame is the one-off relight of its
/// rotated rig, bit for bit, and the hard shadows move (frames differ); compressing the light
/// terms keeps the transport as it is.
#[test]
fn sweeps_and_compression_keep_the_transport() {
    let basis = sunny_basis("sweep");
    let tmp = folder("sweep");
    let dir = tmp.path();
    let relighter = relight::relight::Relighter::new(&basis, Precision::F32).unwrap();
    let sweep = relight::lighting::Sweep {
        parameter: relight::lighting::SweepParameter::EnvironmentRotation { axis: Vec3::Y },
        from: Vec3::ZERO,
        to: Vec3::splat(360.0),
        frames: 5,
        endpoint: false,
    };
    let rigs: Vec<relight::lighting::Rig> = sweep.rigs(&basis.rig).map(|r| r.unwrap()).collect();
    let mut frames = Vec::new();
    relighter
        .sweep(&basis.rig, &sweep, |i, image| {
            assert_eq!(
                image.as_slice(),
                basis.relight_rig(&rigs[i]).unwrap().as_slice(),
                "frame {i}"
            );
            frames.push(image.as_slice().to_vec());
            Ok(())
        })
        .unwrap();
    assert_eq!(frames.len(), 5);
    assert_ne!(frames[0], frames[1], "the turn moves the light");
    let compressed = basis.compress(relight::basis::Rank::Fixed(1)).unwrap();
    assert_eq!(compressed.wavelet, basis.wavelet);
    let path = dir.join("compressed.exr");
    compressed.save(&path, Precision::F32).unwrap();
    assert_eq!(BasisSet::load(&path).unwrap().wavelet, basis.wavelet);
}

/// A wavelet basis written by this release (`tests/data/basis_v3_wavelet.exr`: 8×6, a point
/// light and a 6×4×4 cube, f16) still reads: the format's wavelet parts are a contract.
#[test]
fn a_stored_wavelet_basis_reads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/basis_v3_wavelet.exr");
    let basis = BasisSet::load(&path).unwrap();
    let w = basis.wavelet.as_ref().expect("a wavelet transport");
    assert_eq!(
        (w.settings.size, w.settings.threshold, w.len()),
        (4, 0.05, 727)
    );
    assert_eq!(basis.layer_names(), ["light.key"]);
    let image = basis.relight_rig(&basis.rig).unwrap();
    assert!(
        image.as_slice().iter().all(|v| v.is_finite()) && image.as_slice().iter().any(|&v| v > 0.0)
    );
}
