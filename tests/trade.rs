//! The speed/accuracy trade: what `relight trade` measures is internally consistent (knobs that
//! add no error add none, the reference's own noise is below the rows it judges), the samplers
//! converge at their theoretical rates, and `render --quality` / `--target-error` pick from it.

mod common;

use common::*;
use relight::trade::{self, Knob, TradeOptions, TradeRow, CSV_HEADER};
use std::process::Command;
use tempfile::TempDir;

const BIN: &str = env!("CARGO_BIN_EXE_relight");

/// 40×30 pixels of the two-sphere scene with ambient: every term kind but SH, milliseconds a render.
fn small_scene() -> String {
    two_spheres(40, 30, 4) + &ambient([0.05, 0.05, 0.06])
}

fn options() -> TradeOptions {
    TradeOptions {
        seeds: 2,
        reference_spp: 1024,
        max_spp: 64,
        max_order: 3,
        scale: 1.0,
    }
}

fn rows(t: &trade::Trade, knob: Knob) -> Vec<&TradeRow> {
    t.rows.iter().filter(|r| r.knob == knob).collect()
}

#[test]
fn trade_rows_are_consistent() {
    let t = trade::run(&scene(&small_scene()), &options(), &mut |_| {}).unwrap();
    assert_eq!(t.rows[0].knob, Knob::Reference);
    let spp = rows(&t, Knob::Spp);
    assert_eq!(
        spp.iter().map(|r| r.spp).collect::<Vec<_>>(),
        [1, 2, 4, 8, 16, 32, 64]
    );
    assert!(spp
        .iter()
        .all(|r| r.seeds == 2 && r.basis_bytes == 40 * 30 * 3 * 4 * 3));
    // The reference (2 × 1024 spp) is far less noisy than the best row it judges (64 spp).
    assert!(
        t.reference_error * 4.0 < spp[6].error.relative_rmse,
        "{}",
        trade::table(&t)
    );
    // More samples, less error. Owen-scrambled Sobol converges at least as N^(−3/4) even on
    // pixels crossed by edges, 2^0.75 = 1.68× per doubling; requiring 1.3× (N^(−0.38)) leaves
    // room for the seed-to-seed spread of the 2 pooled seeds.
    for w in spp.windows(2) {
        assert!(
            w[1].error.relative_rmse < w[0].error.relative_rmse / 1.3,
            "{}",
            trade::table(&t)
        );
    }
    // f32 is the full relight itself: zero added error; f16 adds its rounding, ≤ 2⁻¹¹ relative.
    let precision = rows(&t, Knob::Precision);
    assert_eq!(precision[0].versus_full, Some(0.0));
    let f16 = precision[1].versus_full.unwrap();
    assert!(f16 > 0.0 && f16 < 2f64.powi(-11), "f16 adds {f16}");
    assert_eq!(precision[1].basis_bytes * 2, precision[0].basis_bytes);
    // Full rank reproduces the basis to f32 rounding of the SVD route; lower ranks add error.
    let rank = rows(&t, Knob::Rank);
    assert_eq!(rank.len(), 3, "key, sun, ambient");
    assert!(
        rank[2].versus_full.unwrap() < 1e-5,
        "rank 3 of 3 adds {:?}",
        rank[2].versus_full
    );
    assert!(rank[0].versus_full.unwrap() > rank[2].versus_full.unwrap());
    // No environment: no SH order rows; no area light: no view-ray rows.
    assert!(rows(&t, Knob::ShOrder).is_empty());
    assert!(rows(&t, Knob::ViewRays).is_empty());
}

/// With an area light in view, the view-rays knob renders 1, 2, 4, 8 and 16 view rays per
/// sample at the scene's spp. Here the error sits at the lamp's edges (radiance 10 against a
/// sunlit wall of 0.5/π · 0.6 ≈ 0.1), where it falls as (n·spp)^(−3/4) for Owen-scrambled points across a
/// straight edge: 8× from 1 to 16 view rays. Requiring 2.5× leaves room for the wall's
/// shading noise, which view rays do not touch, and for the reference's own error.
#[test]
fn area_light_scenes_get_a_view_rays_knob() {
    let text = header(32, 24, 4, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
        + &lambert("wall", [0.5; 3])
        + &quad([-5.0, -5.0, -1.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0], "wall")
        + &directional("sun", [0.2, 0.1, -1.0], 0.6, [1.0; 3])
        + "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.43, -0.31, 0.0]\nu = [0.83, 0.0, 0.0]\nv = [0.0, 0.57, 0.0]\nradiance = 10.0\n\n";
    let options = TradeOptions {
        seeds: 2,
        reference_spp: 256,
        max_spp: 4,
        max_order: 0,
        scale: 1.0,
    };
    let t = trade::run(&scene(&text), &options, &mut |_| {}).unwrap();
    let view = rows(&t, Knob::ViewRays);
    assert_eq!(
        view.iter().map(|r| r.value.as_str()).collect::<Vec<_>>(),
        ["1", "2", "4", "8", "16"]
    );
    assert!(view.iter().all(|r| r.spp == 4 && r.seeds == 2));
    let (one, sixteen) = (view[0].error.relative_rmse, view[4].error.relative_rmse);
    assert!(
        one > 2.5 * sixteen,
        "{one} vs {sixteen}\n{}",
        trade::table(&t)
    );
}

#[test]
fn qmc_converges_faster_than_random() {
    let t = trade::run(&scene(&small_scene()), &options(), &mut |_| {}).unwrap();
    let slope = |knob, pixels| {
        t.slopes
            .iter()
            .find(|s| s.knob == knob && s.pixels == pixels)
            .unwrap_or_else(|| panic!("no slope for {knob:?} {pixels}\n{}", trade::table(&t)))
            .slope
    };
    // Independent samples: RMSE ∝ N^(−1/2) exactly in expectation; the fit pools 1200 pixels ×
    // 2 seeds over 7 points, so its spread is a few hundredths. Allow ±0.12.
    let random = slope(Knob::SppRandom, "all");
    assert!(
        (random + 0.5).abs() < 0.12,
        "random slope {random}\n{}",
        trade::table(&t)
    );
    // Owen-scrambled Sobol: N^(−3/4) on pixels crossed by an edge, faster on smooth ones; the
    // mix must beat −0.7, and the smooth pixels −0.9.
    let qmc = slope(Knob::Spp, "all");
    let smooth = slope(Knob::Spp, "smooth");
    assert!(
        qmc < -0.7 && smooth < -0.9,
        "QMC slopes {qmc} / {smooth}\n{}",
        trade::table(&t)
    );
}

#[test]
fn environment_scenes_get_an_order_knob() {
    let text = two_spheres(24, 18, 4)
        + "[environment]\ntype = \"sky\"\nsun_direction = [0.5, 0.8, 0.3]\nsun_radius = 20.0\nsun_radiance = [4.0, 4.0, 3.5]\nshadows = true\n";
    let options = TradeOptions {
        seeds: 1,
        reference_spp: 64,
        max_spp: 8,
        max_order: 3,
        scale: 1.0,
    };
    let t = trade::run(&scene(&text), &options, &mut |_| {}).unwrap();
    let orders = rows(&t, Knob::ShOrder);
    assert_eq!(
        orders.iter().map(|r| r.sh_order).collect::<Vec<_>>(),
        [Some(0), Some(1), Some(2), Some(3)]
    );
    // (L+1)² term images, plus the two lights.
    for (l, r) in orders.iter().enumerate() {
        assert_eq!(
            r.basis_bytes,
            ((l + 1) * (l + 1) + 2) as u64 * 24 * 18 * 3 * 4
        );
    }
}

#[test]
fn bad_options_are_clear_errors() {
    let s = scene(&small_scene());
    for (options, needle) in [
        (
            TradeOptions {
                scale: 0.0,
                ..options()
            },
            "--scale",
        ),
        (
            TradeOptions {
                scale: 1.5,
                ..options()
            },
            "--scale",
        ),
        (
            TradeOptions {
                reference_spp: 128,
                ..options()
            },
            "4 × --max-spp",
        ),
        (
            TradeOptions {
                seeds: 0,
                ..options()
            },
            "at least 1",
        ),
    ] {
        let e = trade::run(&s, &options, &mut |_| {})
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    }
}

fn write_scene(dir: &TempDir) -> std::path::PathBuf {
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, small_scene()).unwrap();
    path
}

fn run(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn cli_writes_csv_plot_and_table_and_render_picks_from_it() {
    let dir = TempDir::new().unwrap();
    let scene_path = write_scene(&dir);
    let out = dir.path().join("trade");
    let (ok, stdout, stderr) = run(&[
        "trade",
        scene_path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--seeds",
        "1",
        "--max-spp",
        "16",
        "--reference-spp",
        "256",
    ]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("| spp | 16 |") && stdout.contains("convergence"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("trade.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some(CSV_HEADER));
    let read = trade::read_csv(&out.join("trade.csv")).unwrap();
    assert_eq!(read.len(), csv.lines().count() - 1);
    let png = image::open(out.join("trade.png")).unwrap();
    assert_eq!((png.width(), png.height()), trade::PLOT_SIZE);

    // --target-error from the measured file: the fewest measured spp within the target.
    let target = read
        .iter()
        .filter(|r| r.knob == Knob::Spp)
        .find(|r| r.spp == 8)
        .unwrap()
        .error
        .relative_rmse
        * 1.0001;
    let basis = dir.path().join("b.exr");
    let (ok, stdout, stderr) = run(&[
        "render",
        scene_path.to_str().unwrap(),
        "-o",
        basis.to_str().unwrap(),
        "--target-error",
        &target.to_string(),
        "--trade",
        out.join("trade.csv").to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("picked 8 spp"), "{stdout}");
    assert_eq!(relight::BasisSet::load(&basis).unwrap().meta.spp, 8);
}

#[test]
fn quality_preset_runs_a_pilot_and_says_what_it_picked() {
    let dir = TempDir::new().unwrap();
    let scene_path = write_scene(&dir);
    let basis = dir.path().join("b.exr");
    let (ok, stdout, stderr) = run(&[
        "render",
        scene_path.to_str().unwrap(),
        "-o",
        basis.to_str().unwrap(),
        "--quality",
        "draft",
    ]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("pilot trade") && stdout.contains("picked") && stdout.contains("0.1"),
        "{stdout}{stderr}"
    );
    let spp = relight::BasisSet::load(&basis).unwrap().meta.spp;
    assert!(stdout.contains(&format!("picked {spp} spp")), "{stdout}");
    for (args, needle) in [
        (
            vec!["--quality", "best"],
            "invalid value 'best' for '--quality <QUALITY>' (possible values: draft, preview, final)",
        ),
        (
            vec!["--quality", "final", "--spp", "4"],
            "the argument '--quality <QUALITY>' cannot be used with '--spp <SPP>'",
        ),
        (
            vec!["--target-error", "2"],
            "invalid value '2' for '--target-error <TARGET_ERROR>': must be strictly between 0 and 1",
        ),
        (
            vec!["--trade", "x.csv"],
            "required arguments were not provided: <--quality <QUALITY>|--target-error <TARGET_ERROR>>",
        ),
    ] {
        let mut all = vec![
            "render",
            scene_path.to_str().unwrap(),
            "-o",
            basis.to_str().unwrap(),
        ];
        all.extend(args);
        let (ok, _, stderr) = run(&all);
        assert!(
            !ok && stderr.contains(needle) && stderr.lines().count() == 1,
            "{stderr}"
        );
    }
}
