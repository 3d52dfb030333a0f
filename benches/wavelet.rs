//! The wavelet environment basis against SH on `scenes/city.toml` (sun 35000× the sky) and a
//! glossy variant (every material Phong with a sharp lobe), 320×240, against `direct` (the full
//! map, importance-sampled) at high spp: per basis, the relative RMSE over the pixels that see a
//! surface, the bytes of what is relit (SH: K term images in f32; wavelet: its entries, 16
//! bytes each in memory, plus 8 per pixel of row offsets), the render time and the time to
//! relight under the map rotated by 37° about y (not a cube symmetry: the map is resampled
//! onto the cube every frame), the median of 9, f32 and f16.
//!
//! The wavelet basis is rendered once per cube size with a loose cut and then cut again
//! (`WaveletTransport::cut`) to each threshold, as a render with that threshold would store.
//! Run with `cargo bench --bench wavelet` (about 30 minutes); `WAVELET_BENCH_QUICK=1` renders at
//! 160×120 (a few minutes); `WAVELET_BENCH_BASIS=FILE` only times the rotated relight of a
//! stored basis (`relight render scenes/city_wavelet.toml -o FILE`).

mod common;

use common::{relative_rmse, surface_pixels, time};
use relight::basis::WaveletTransport;
use relight::relight::Relighter;
use relight::{render_basis, render_direct, BasisSet, Image, NoProgress, Plan, Precision, Scene};

/// `scenes/city.toml` at `size`, `spp`, with `environment` lines added and, for the glossy
/// variant, sharp Phong lobes on every material.
fn city(glossy: bool, (width, height): (u32, u32), spp: u32, environment: &str) -> Scene {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
    let mut text = std::fs::read_to_string(format!("{dir}/city.toml")).expect("scenes/city.toml");
    text = text
        .replace("width = 320", &format!("width = {width}"))
        .replace("height = 240", &format!("height = {height}"))
        .replace("spp = 64", &format!("spp = {spp}"))
        .replace("sh_order = 8\n", "")
        .replace("window = \"hanning\"\n", "");
    if glossy {
        text = text
            .replace(
                "type = \"lambert\"\nalbedo = [0.8, 0.8, 0.8]",
                "type = \"phong\"\ndiffuse = [0.3, 0.3, 0.3]\nspecular = [0.5, 0.5, 0.5]\nexponent = 200.0",
            )
            .replace(
                "type = \"lambert\"\nalbedo = [0.5, 0.48, 0.45]",
                "type = \"phong\"\ndiffuse = [0.3, 0.28, 0.26]\nspecular = [0.2, 0.2, 0.2]\nexponent = 50.0",
            );
    }
    text.push_str(environment);
    Scene::from_toml(&text, "city.toml", dir).expect("the bench scene")
}

/// Median time in ms of relighting `basis` under its rig rotated by 37° about y.
fn relight_ms(basis: &BasisSet, precision: Precision) -> f64 {
    let relighter = Relighter::new(basis, precision).expect("relighter");
    let mut rig = basis.rig.clone();
    let env = rig.environment.as_mut().expect("an environment");
    env.rotation = glam::Mat3::from_rotation_y(37f32.to_radians()) * env.rotation;
    let mut image = Image::new(basis.meta.width, basis.meta.height);
    relighter.relight_rig_into(&rig, &mut image).unwrap();
    let mut times: Vec<f64> = (0..9)
        .map(|_| time(|| relighter.relight_rig_into(&rig, &mut image).unwrap()).1 * 1e3)
        .collect();
    times.sort_by(f64::total_cmp);
    times[4]
}

fn main() {
    if let Ok(file) = std::env::var("WAVELET_BENCH_BASIS") {
        let basis = BasisSet::load(std::path::Path::new(&file)).expect("a basis file");
        let w = basis.wavelet.as_ref().expect("a wavelet basis");
        let pixels = (basis.meta.width * basis.meta.height) as f64;
        // What the f16 records add: the relit image against the f32 one, over every pixel.
        let image = |precision| {
            let mut out = Image::new(basis.meta.width, basis.meta.height);
            let relighter = Relighter::new(&basis, precision).unwrap();
            relighter.relight_rig_into(&basis.rig, &mut out).unwrap();
            out
        };
        let every = vec![true; pixels as usize];
        println!(
            "{file}: {:.0} coefficients per pixel; relight under the map rotated 37°: {:.2} ms (f32), {:.2} ms (f16); f16 against f32: relative RMSE {:.2e}",
            w.len() as f64 / pixels,
            relight_ms(&basis, Precision::F32),
            relight_ms(&basis, Precision::F16),
            relative_rmse(&image(Precision::F16), &image(Precision::F32), &every)
        );
        return;
    }
    let quick = std::env::var("WAVELET_BENCH_QUICK").is_ok();
    let (size, reference_spp) = if quick {
        ((160, 120), 2048)
    } else {
        ((320, 240), 2048)
    };
    let pixels = (size.0 * size.1) as usize;
    for glossy in [false, true] {
        let name = if glossy { "glossy city" } else { "city" };
        let reference_scene = city(glossy, size, reference_spp, "");
        let (reference, t_ref) = time(|| {
            let plan = Plan::new(&reference_scene);
            render_direct(&reference_scene, &plan, &reference_scene.rig(), &NoProgress).unwrap()
        });
        // The reference's own noise: a second seed's render differs by √2 times it.
        let other = {
            let mut s = reference_scene.clone();
            s.render.seed = 1;
            render_direct(&s, &Plan::new(&s), &s.rig(), &NoProgress).unwrap()
        };
        let surface: Vec<bool> = {
            let s = city(
                glossy,
                size,
                1,
                "basis = \"wavelet\"\ncube_size = 2\nwavelet_samples = 1\n",
            );
            surface_pixels(&render_basis(&s, &Plan::new(&s), &NoProgress).unwrap())
        };
        println!(
            "\n{name}: {}×{}, bases at 64 spp; reference: direct, {reference_spp} spp, {t_ref:.1} s, its own noise {:.4} (relative RMSE to a second seed / √2)",
            size.0,
            size.1,
            relative_rmse(&other, &reference, &surface) / 2f64.sqrt()
        );
        println!("| basis | settings | rel. RMSE | MiB | render s | relight ms (f32) | relight ms (f16) |");
        println!("|---|---|---|---|---|---|---|");
        for (order, window) in [2, 4, 6, 8]
            .into_iter()
            .flat_map(|l| [(l, "none"), (l, "hanning")])
        {
            let mut s = city(glossy, size, 64, &format!("window = \"{window}\"\n"));
            s.render.sh_order = relight::scene::ShOrder::Fixed(order);
            let (basis, t_render) = time(|| render_basis(&s, &Plan::new(&s), &NoProgress).unwrap());
            let image = basis.relight_rig(&basis.rig).unwrap();
            let bytes = basis.data.len() * 4;
            println!(
                "| SH | L = {order}, {} terms, window {window} | {:.4} | {:.1} | {t_render:.1} | {:.2} | {:.2} |",
                basis.terms.len(),
                relative_rmse(&image, &reference, &surface),
                bytes as f64 / (1 << 20) as f64,
                relight_ms(&basis, Precision::F32),
                relight_ms(&basis, Precision::F16),
            );
        }
        // N = 64 renders 4× the rays of N = 32 (8 minutes here): the Lambertian city only.
        let sizes: &[usize] = match (quick, glossy) {
            (true, _) | (false, true) => &[16, 32],
            (false, false) => &[16, 32, 64],
        };
        for &n in sizes {
            let samples = if n >= 64 { 8 } else { 16 };
            let kept = (6 * n * n).min(2048);
            let s = city(
                glossy,
                size,
                64,
                &format!("basis = \"wavelet\"\ncube_size = {n}\nwavelet_threshold = 0.0\nwavelet_kept = {kept}\nwavelet_samples = {samples}\n"),
            );
            let (full, t_render) = time(|| render_basis(&s, &Plan::new(&s), &NoProgress).unwrap());
            let loose: &WaveletTransport = full.wavelet.as_ref().unwrap();
            for threshold in [0.0, 0.01, 0.03, 0.1] {
                let basis = BasisSet {
                    wavelet: Some(loose.cut(threshold, kept)),
                    ..full.clone()
                };
                let w = basis.wavelet.as_ref().unwrap();
                let image = basis.relight_rig(&basis.rig).unwrap();
                println!(
                    "| wavelet | N = {n}, threshold {threshold}, ≤ {kept} kept, {samples} samples: {:.0} per pixel | {:.4} | {:.1} | {t_render:.1} | {:.2} | {:.2} |",
                    w.len() as f64 / pixels as f64,
                    relative_rmse(&image, &reference, &surface),
                    w.bytes(relight::Precision::F32) as f64 / (1 << 20) as f64,
                    relight_ms(&basis, Precision::F32),
                    relight_ms(&basis, Precision::F16),
                );
            }
        }
    }
}
