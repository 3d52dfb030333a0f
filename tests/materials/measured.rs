//! The MERL table: Lambert and Phong tabulated with `write_merl`, read back and compared with
//! the analytic model; truncated, mis-dimensioned and missing files give one clear line.

use super::properties::measured_phong;
use super::*;
use relight::material::{write_merl, Lambert, Measured, Phong, MERL_FILE_BYTES};
use std::path::Path;

pub(crate) fn phong5() -> Phong {
    Phong {
        diffuse: Vec3::splat(0.2),
        specular: Vec3::splat(0.6),
        exponent: 5.0,
    }
}

/// θh and θd of a pair (f64).
fn half_diff_angles(wo: Vec3, wi: Vec3) -> (f64, f64) {
    let (o, i) = (wo.as_dvec3(), wi.as_dvec3());
    let h = (o + i).normalize();
    (
        h.z.clamp(-1.0, 1.0).acos(),
        i.dot(h).clamp(-1.0, 1.0).acos(),
    )
}

/// The interpolated region: θh up to its last sample (89/90)²·90°, θd up to 89°.
fn interpolated(wo: Vec3, wi: Vec3) -> bool {
    let (th, td) = half_diff_angles(wo, wi);
    th <= (89.0f64 / 90.0).powi(2) * PI / 2.0 && td <= 89.0 / 90.0 * PI / 2.0
}

#[test]
fn tabulated_lambert_reads_back_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lambert.binary");
    let lambert = Lambert {
        albedo: Vec3::new(0.8, 0.5, 0.25),
    };
    write_merl(&path, |_, _| lambert.albedo * std::f32::consts::FRAC_1_PI).unwrap();
    assert_eq!(
        std::fs::metadata(&path).unwrap().len() as usize,
        MERL_FILE_BYTES
    );
    let measured = Measured::load(&path).unwrap();
    for (wo, wi) in direction_pairs(4096) {
        let (got, want) = (measured.eval(wo, wi), lambert.eval(wo, wi));
        // Every cell holds fl32(a/π)/scale in f64 and reads back as the same f32 (the f64
        // round trip errs by 2e-16, far below half an f32 ulp); the f64 interpolation weights
        // sum to 1 within 1e-15: the f32 result is the cell value to one rounding, ≤ u.
        assert!(
            (got - want).abs().max_element() <= U * want.max_element(),
            "{got} vs {want} at wo={wo} wi={wi}"
        );
    }
    // The albedo at normal incidence: the midpoint rule of a constant, to f64→f32 rounding.
    let a = measured.ambient_albedo();
    assert!((a - lambert.albedo).abs().max_element() <= 4.0 * U, "{a}");
}

#[test]
fn tabulated_phong_reads_back_within_the_interpolation_bound() {
    let measured = measured_phong();
    let phong = phong5();
    // Trilinear interpolation errs by ≤ Σ_axes Δ²/8 · max|∂²f/∂x²|. Each angle moves the Phong
    // angle α by at most twice its own change (rotating h by δ turns the mirror direction by
    // 2δ), and |d²/dα² cosⁿα| ≤ n², |d/dα cosⁿα| ≤ n, |∂²α/∂x²| ≤ 4, so
    // |∂²f/∂x²| ≤ ks (n+2)/(2π) (4n² + 4n) = 80.2 for n = 5, ks = 0.6. Spacings: θh ≤ 0.0347 rad
    // (the square-root mapping's last step), θd and φd 0.01745 rad:
    // (0.0347² + 2·0.01745²)/8 · 80.2 = 0.0182 absolute (the peak f is 0.73). Measured: 6.3e-4
    // (the bound takes every second derivative at its maximum at once).
    let bound = 0.0182;
    let mut worst: f32 = 0.0;
    let mut checked = 0;
    for (wo, wi) in direction_pairs(20_000) {
        if !interpolated(wo, wi) {
            continue;
        }
        let err = (measured.eval(wo, wi) - phong.eval(wo, wi))
            .abs()
            .max_element();
        worst = worst.max(err);
        checked += 1;
        assert!(err <= bound, "error {err} > {bound} at wo={wo} wi={wi}");
    }
    assert!(
        checked > 19_000,
        "only {checked} pairs in the interpolated region"
    );
    // The bound is not vacuous: interpolation does err (a table that ignored its input would
    // fail above; one read with the wrong index mapping errs by ~0.5).
    assert!(worst > 1e-4, "suspiciously exact: {worst}");
    eprintln!("measured phong n = 5: worst interpolation error {worst} (bound {bound})");
}

fn load_error(path: &Path) -> String {
    Measured::load(path).unwrap_err().to_string()
}

#[test]
fn bad_files_give_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let header = |dims: [i32; 3]| {
        dims.iter()
            .flat_map(|d| d.to_le_bytes())
            .collect::<Vec<u8>>()
    };

    let truncated = dir.path().join("truncated.binary");
    let mut bytes = header([90, 90, 180]);
    bytes.extend(std::iter::repeat_n(0u8, 1000));
    std::fs::write(&truncated, &bytes).unwrap();
    let e = load_error(&truncated);
    assert!(
        e.contains("truncated.binary")
            && e.contains(&format!("expected {MERL_FILE_BYTES} bytes, got 1012")),
        "{e}"
    );

    let wrong = dir.path().join("wrong.binary");
    let mut bytes = header([90, 90, 360]);
    bytes.resize(MERL_FILE_BYTES, 0);
    std::fs::write(&wrong, &bytes).unwrap();
    let e = load_error(&wrong);
    assert!(
        e.contains("wrong.binary") && e.contains("dimensions 90×90×360"),
        "{e}"
    );

    let tiny = dir.path().join("tiny.binary");
    std::fs::write(&tiny, [1u8, 2, 3]).unwrap();
    assert!(
        load_error(&tiny).contains("expected"),
        "{}",
        load_error(&tiny)
    );

    let e = load_error(&dir.path().join("missing.binary"));
    assert!(
        e.contains("missing.binary") && e.contains("cannot read"),
        "{e}"
    );
    for e in [load_error(&truncated), load_error(&wrong)] {
        assert!(!e.contains('\n'), "{e}");
    }
}

#[test]
fn negative_entries_are_missing_data() {
    // MERL marks missing samples with negative values: they read as 0, not as negative f.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("negative.binary");
    write_merl(&path, |_, _| Vec3::splat(-1.0)).unwrap();
    let m = Measured::load(&path).unwrap();
    assert_eq!(m.eval(at(0.5, 0.0), at(0.7, 2.0)), Vec3::ZERO);
    assert_eq!(m.ambient_albedo(), Vec3::ZERO);
}

/// `(θd, φd)` of a pair as `measured.rs` defines them (h → z by −φh about z, −θh about y).
fn difference_angles(wo: Vec3, wi: Vec3) -> (f64, f64) {
    let (o, i) = (wo.as_dvec3(), wi.as_dvec3());
    let h = (o + i).normalize();
    let (theta_h, phi_h) = ((h.x * h.x + h.y * h.y).sqrt().atan2(h.z), h.y.atan2(h.x));
    let (s, c) = phi_h.sin_cos();
    let v = DVec3::new(i.x * c + i.y * s, i.y * c - i.x * s, i.z);
    let (s, c) = theta_h.sin_cos();
    let d = DVec3::new(v.x * c - v.z * s, v.y, v.x * s + v.z * c);
    ((d.x * d.x + d.y * d.y).sqrt().atan2(d.z), d.y.atan2(d.x))
}

/// The pair at `(θh, θd, φd)` with φh = `phi_h`.
fn pair(theta_h: f64, theta_d: f64, phi_d: f64, phi_h: f64) -> (Vec3, Vec3) {
    let d = DVec3::new(
        theta_d.sin() * phi_d.cos(),
        theta_d.sin() * phi_d.sin(),
        theta_d.cos(),
    );
    let (s, c) = theta_h.sin_cos();
    let wi = DVec3::new(d.x * c + d.z * s, d.y, -d.x * s + d.z * c);
    let h = DVec3::new(s, 0.0, c);
    let wo = 2.0 * wi.dot(h) * h - wi;
    let (s, c) = phi_h.sin_cos();
    let rotate = |v: DVec3| DVec3::new(v.x * c - v.y * s, v.x * s + v.y * c, v.z).as_vec3();
    (rotate(wo), rotate(wi))
}

#[test]
fn phi_d_interpolates_across_its_wrap() {
    // g = 1 + ½ sin 2φd has period π (reciprocal) but no mirror symmetry, so its slope at
    // φd = π is 1: holding the last cell instead of wrapping to φd = 0 would err by up to 1°
    // = 0.017. Trilinear interpolation of g errs by ≤ Δφ²/8·|g''| = 0.01745²/8·2 = 7.6e-5
    // (θh, θd do not enter), plus f32 rounding: 1e-4.
    let g = |phi_d: f64| 1.0 + 0.5 * (2.0 * phi_d).sin();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("phi.binary");
    write_merl(&path, |wo, wi| {
        Vec3::splat(g(difference_angles(wo, wi).1) as f32)
    })
    .unwrap();
    let m = Measured::load(&path).unwrap();
    let mut rng = Rng(11);
    for i in 0..2000 {
        // Half the points in the last φd cell [179°, 180°) (and its reciprocal twin near 0).
        let phi_d = if i % 2 == 0 {
            (179.0 + rng.next_f32() as f64) / 180.0 * PI
        } else {
            rng.next_f32() as f64 * 2.0 * PI
        };
        let (wo, wi) = pair(0.3, 0.5, phi_d, rng.next_f32() as f64 * 6.0);
        let (got, want) = (m.eval(wo, wi).x as f64, g(difference_angles(wo, wi).1));
        assert!((got - want).abs() <= 1e-4, "φd = {phi_d}: {got} vs {want}");
        let back = m.eval(wi, wo).x as f64;
        assert!(
            (back - want).abs() <= 1e-4,
            "swapped, φd = {phi_d}: {back} vs {want}"
        );
    }
}
