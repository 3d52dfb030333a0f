//! Measurements of low-rank compression (`relight::basis::compress`), printed as tables: the
//! numbers quoted in `src/basis/compress.rs` and docs/performance.md ("Low-rank bases") come
//! from here. They assert nothing (a measurement cannot fail), so they are a bench, not tests:
//!
//! - `gram_route_vs_thin_svd`: the Gram route's time and accuracy against faer's thin SVD;
//! - `measure_error_against_rank`: relative RMSE against rank, lighting-scaled and raw;
//! - `relight_time`: relight time, uncompressed against two ranks.
//!
//! `cargo bench --bench compress` runs all three (minutes: they render large bases);
//! `cargo bench --bench compress -- NAME` only those whose name contains NAME.

#[path = "../tests/common/mod.rs"]
mod fixtures;

use fixtures::*;
use relight::basis::{relative_rmse, Decomposition, Rank};
use relight::lighting::Weight;
use relight::{BasisSet, Scene};
use std::path::Path;

/// The measurements, by name.
const PROGRAMS: [(&str, fn()); 3] = [
    ("gram_route_vs_thin_svd", gram_route_vs_thin_svd),
    ("measure_error_against_rank", measure_error_against_rank),
    ("relight_time", relight_time),
];

/// Runs every measurement whose name contains one of the arguments (all without any; the
/// `--bench` flag cargo passes is not a filter).
fn main() {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    for (name, program) in PROGRAMS {
        if filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str())) {
            println!("{name}:");
            program();
        }
    }
}

/// The basis data, K images of N floats in order.
fn data(basis: &BasisSet) -> &[f32] {
    basis.data.as_slice().unwrap()
}

/// The relit image of `w`, as floats.
fn relit(basis: &BasisSet, w: &[Weight]) -> Vec<f32> {
    basis.relight(w).unwrap().as_slice().to_vec()
}

/// Measures the Gram route against faer's thin SVD of A (f64), unscaled so that both decompose
/// the same matrix, at 640×480 with K = 25 and at 1000×1000 with K = 100 (N = 3·10⁶):
/// `cargo bench --bench compress -- gram_route`.
fn gram_route_vs_thin_svd() {
    use std::time::Instant;
    for (order, width, height) in [(4u32, 640u32, 480u32), (9, 1000, 1000)] {
        let text = sh_scene_text(order, false)
            .replace("width = 48", &format!("width = {width}"))
            .replace("height = 36", &format!("height = {height}"))
            .replace("spp = 4", "spp = 1");
        let start = Instant::now();
        let full = basis(&scene(&text));
        let (k, n) = (full.terms.len(), data(&full).len() / full.terms.len());
        println!(
            "basis: K = {k}, N = {n}, rendered in {:.2} s",
            start.elapsed().as_secs_f64()
        );
        let start = Instant::now();
        let decomposition = Decomposition::with_scales(&full, Some(&vec![1.0; k])).unwrap();
        let gram = start.elapsed();
        let low = decomposition.compress(&full, k / 4).unwrap();
        let all = start.elapsed();
        println!(
            "Gram route: decomposition {:.3} s, components (r = {}) {:.3} s",
            gram.as_secs_f64(),
            k / 4,
            (all - gram).as_secs_f64()
        );
        let start = Instant::now();
        drop(low);
        let scaled = Decomposition::new(&full).unwrap();
        println!(
            "lighting-scaled decomposition {:.3} s",
            start.elapsed().as_secs_f64()
        );
        drop(scaled);
        let start = Instant::now();
        let a = faer::Mat::<f64>::from_fn(n, k, |i, t| data(&full)[t * n + i] as f64);
        let copy = start.elapsed();
        let svd = a.thin_svd().unwrap();
        let total = start.elapsed();
        let s = svd.S().column_vector();
        let sigma = &decomposition.singular_values;
        let worst = (0..k).map(|j| (s[j] - sigma[j]).abs()).fold(0.0, f64::max) / s[0];
        println!(
            "thin SVD of A: copy to f64 {:.3} s ({:.0} MiB), SVD {:.3} s; max |σ_svd − σ_gram| / σ₁ = {worst:.2e}",
            copy.as_secs_f64(),
            (n * k * 8) as f64 / (1 << 20) as f64,
            (total - copy).as_secs_f64()
        );
        println!("σ_K/σ₁ = {:.2e}", sigma[k - 1] / sigma[0]);
    }
}

/// The table in docs/performance.md: error against rank for the demo (640×480, 16 spp, K = 4) under its four
/// lightings, and for `scenes/city.toml` (K = 81, at 16 spp) under its own sky, the sky rotated
/// and another map (`scenes/env/courtyard_256.exr`);
/// lighting-scaled (the default) and raw SVD of A. Relative RMSE of the term sum.
/// `cargo bench --bench compress -- measure`
fn measure_error_against_rank() {
    use relight::Lighting;
    use std::time::Instant;
    let table =
        |name: &str, full: &BasisSet, lightings: &[(&str, relight::Rig)], ranks: &[usize]| {
            let k = full.terms.len();
            for (label, scales) in [("lighting-scaled", None), ("raw A", Some(vec![1.0; k]))] {
                let start = Instant::now();
                let decomposition = Decomposition::with_scales(full, scales.as_deref()).unwrap();
                println!(
                    "{name} ({label}): K = {k}, decomposition {:.3} s",
                    start.elapsed().as_secs_f64()
                );
                let names: Vec<&str> = lightings.iter().map(|(n, _)| *n).collect();
                println!("  r   e_r        {}", names.join("  "));
                for &r in ranks {
                    let start = Instant::now();
                    let low = decomposition.compress(full, r).unwrap();
                    let time = start.elapsed().as_secs_f64();
                    let errors: Vec<String> = lightings
                        .iter()
                        .map(|(_, rig)| {
                            let w = rig.weights(&full.terms);
                            format!("{:.2e}", relative_rmse(&relit(&low, &w), &relit(full, &w)))
                        })
                        .collect();
                    println!(
                        "  {r:3} {:.2e}   {}   (components {time:.3} s)",
                        decomposition.truncation_error(r),
                        errors.join("  ")
                    );
                }
            }
        };
    let start = Instant::now();
    let demo = basis(&Scene::from_toml(relight::demo::SCENE, "demo.toml", ".").unwrap());
    println!("demo rendered in {:.2} s", start.elapsed().as_secs_f64());
    let lightings: Vec<(&str, relight::Rig)> = relight::demo::LIGHTINGS
        .iter()
        .map(|(stem, text)| {
            (
                *stem,
                Lighting::from_toml(text, stem)
                    .unwrap()
                    .apply(&demo.rig)
                    .unwrap(),
            )
        })
        .collect();
    table("demo", &demo, &lightings, &[1, 2, 3, 4]);

    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut city = Scene::load(&root.join("scenes/city.toml")).unwrap();
    city.render.spp = 16;
    let start = Instant::now();
    let city = basis(&city);
    println!("city rendered in {:.2} s", start.elapsed().as_secs_f64());
    let rotated = Lighting::from_toml(
        "[environment]\nrotation = { axis = [0.0, 1.0, 0.0], degrees = 90.0 }\n",
        "rotate",
    )
    .unwrap();
    let courtyard = root.join("scenes/env/courtyard_256.exr");
    let other = Lighting::from_toml(
        &format!(
            "[environment]\nfile = {:?}\n",
            courtyard.display().to_string()
        ),
        "courtyard",
    )
    .unwrap();
    let lightings = vec![
        ("scene", city.rig.clone()),
        ("rotated 90°", rotated.apply(&city.rig).unwrap()),
        ("courtyard map", other.apply(&city.rig).unwrap()),
    ];
    table(
        "city",
        &city,
        &lightings,
        &[1, 2, 4, 9, 16, 20, 25, 36, 49, 64, 81],
    );
}

/// Relight time, uncompressed against ranks K/4 and K/2, at 1024×1024 with K = 25 (SH order 4):
/// `cargo bench --bench compress -- relight_time`.
fn relight_time() {
    use std::time::Instant;
    let text = sh_scene_text(4, false)
        .replace("width = 48", "width = 1024")
        .replace("height = 36", "height = 1024")
        .replace("spp = 4", "spp = 1");
    let full = basis(&scene(&text));
    let k = full.terms.len();
    let w = full.default_weights();
    let mut image = relight::Image::new(full.meta.width, full.meta.height);
    let mut time = |b: &BasisSet| {
        let mut times: Vec<f64> = (0..30)
            .map(|_| {
                let start = Instant::now();
                b.relight_into(&w, &mut image).unwrap();
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        times.sort_by(f64::total_cmp);
        times[times.len() / 2]
    };
    println!("1024², K = {k}: {:.2} ms", time(&full));
    for r in [k / 4, k / 2] {
        let low = full.compress(Rank::Fixed(r)).unwrap();
        println!("  rank {r}: {:.2} ms", time(&low));
    }
}
