//! Degenerate geometry and sizes: zero-area triangles, coincident vertices, zero-length (and
//! tiny or huge) normals in an OBJ, a camera inside a sphere, 1×1 images, and a 4096² basis
//! over the memory budget.

use super::*;
use relight::geometry::SceneGeometry;
use relight::io::{read_exr_rgb, save_image};
use relight::{render_basis, NoProgress, Plan, Precision};
use std::f64::consts::PI;
use std::path::Path;

/// The unit square x ∈ [0, 1], z ∈ [−1, 0] at y = 0 (two triangles, normal +y), then
/// degenerate faces: collinear vertices (1 5 2), repeated indices (2 2 3), coincident
/// positions (3 and 6), and a single point (4 4 4). `{n}` is replaced by each face's `//vn`.
const DEGENERATE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nv 0.5 0 0\nv 1 0 -1\n\
    f 1{n} 2{n} 3{n}\nf 1{n} 3{n} 4{n}\nf 1{n} 5{n} 2{n}\nf 2{n} 2{n} 3{n}\nf 1{n} 3{n} 6{n}\n\
    f 4{n} 4{n} 4{n}\n";

/// The OBJ with every vertex's normal `vn` (or none).
fn obj(vn: Option<&str>) -> String {
    match vn {
        None => DEGENERATE_OBJ.replace("{n}", ""),
        Some(vn) => format!("vn {vn}\n") + &DEGENERATE_OBJ.replace("{n}", "//1"),
    }
}

/// Writes `obj` into `dir` and loads the mesh (shading `shading`) under a light straight down,
/// seen straight down from above the square's centre at 9×9 pixel centres.
fn mesh_scene(dir: &Path, obj: &str, shading: &str) -> Scene {
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let text = down_header(9, 9, 1, "center", [0.5, 2.0, -0.5])
        + &lambert("m", ALBEDO)
        + &mesh("m.obj", shading, "m")
        + &directional("sun", [0.0, -1.0, 0.0], 1.0, [1.0; 3]);
    scene_in(&text, dir)
}

/// Checks every pixel: `albedo/π · cos_shading` where the centre ray hits the square (1e-4 away
/// from its edges and diagonal, beyond f32 doubt), 0 where it misses by as much.
fn check_square(scene: &Scene, cos_shading: f64, what: &str) {
    assert_eq!(
        SceneGeometry::build(&scene.shapes).primitive_count(),
        2,
        "{what}"
    );
    let basis = basis(scene);
    assert_finite(basis.data.iter(), what);
    let (mut inside, mut outside) = (0, 0);
    for y in 0..9 {
        for x in 0..9 {
            let (o, d) = centre_ray(scene, x, y);
            let p = o + d * (-o.y / d.y);
            let margin = p.x.min(1.0 - p.x).min(-p.z).min(1.0 + p.z);
            let diagonal = (p.x + p.z).abs(); // the shared edge of the two triangles
            for c in 0..3 {
                let got = basis.data[[0, y as usize, x as usize, c]] as f64;
                if margin > 1e-4 && diagonal > 1e-4 {
                    // f = albedo·(1/π): 1.5 roundings; cosθ from the (re)normalised shading
                    // normal ≤ 3; the product 1; Gouraud's blend Σ b_i·v_i with b0 = 1 − b1 − b2
                    // adds ≤ 4: ≤ 10u; 16u with margin.
                    let want = ALBEDO[c] as f64 / PI * cos_shading;
                    assert_rel(got, want, 16.0 * U, &format!("{what}: ({x}, {y}) {c}"));
                    inside += (c == 0) as usize;
                } else if margin < -1e-4 {
                    assert_eq!(got, 0.0, "{what}: ({x}, {y}) misses the square");
                    outside += (c == 0) as usize;
                }
            }
        }
    }
    assert!(
        inside > 20 && outside > 10,
        "{what}: {inside} inside, {outside} outside"
    );
}

#[test]
fn zero_area_faces_and_coincident_vertices_are_dropped() {
    let dir = tempfile::tempdir().unwrap();
    for shading in ["flat", "gouraud", "phong"] {
        // Without normals (area-weighted ones are computed; the degenerate faces add zero).
        check_square(&mesh_scene(dir.path(), &obj(None), shading), 1.0, shading);
    }
}

#[test]
fn zero_length_normals_fall_back_to_the_face_normal() {
    let dir = tempfile::tempdir().unwrap();
    for shading in ["flat", "gouraud", "phong"] {
        let scene = mesh_scene(dir.path(), &obj(Some("0 0 0")), shading);
        check_square(&scene, 1.0, &format!("vn 0 0 0, {shading}"));
    }
}

#[test]
fn tiny_and_huge_normals_keep_their_direction() {
    // (1, 1, 0)·s for s = 1e-30 (|n|² underflows to 0), 1e-20 (subnormal) and 1e30 (Inf): the
    // file's direction (1, 1, 0)/√2 is still well defined and must be used, not the face's.
    let dir = tempfile::tempdir().unwrap();
    for vn in ["1e-30 1e-30 0", "1e-20 1e-20 0", "1e30 1e30 0", "1 1 0"] {
        for (shading, cos) in [
            ("gouraud", 0.5f64.sqrt()),
            ("phong", 0.5f64.sqrt()),
            ("flat", 1.0),
        ] {
            let scene = mesh_scene(dir.path(), &obj(Some(vn)), shading);
            check_square(&scene, cos, &format!("vn {vn}, {shading}"));
        }
    }
}

#[test]
fn a_mesh_of_only_degenerate_faces_is_refused_naming_the_file() {
    // Nothing of it can be seen: a scene that renders it would be silently black. (Degenerate
    // faces among good ones are skipped; see the square tests above.)
    let dir = tempfile::tempdir().unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 1 0 0\nf 1 2 3\nf 2 4 1\nf 1 1 1\n";
    std::fs::write(dir.path().join("m.obj"), obj).unwrap();
    let text = down_header(9, 9, 1, "center", [0.5, 2.0, -0.5])
        + &lambert("m", ALBEDO)
        + &mesh("m.obj", "phong", "m")
        + &directional("sun", [0.0, -1.0, 0.0], 1.0, [1.0; 3]);
    let err = relight::Scene::from_toml(&text, "test.toml", dir.path())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("`shape[0].file`") && err.contains("m.obj") && err.contains("degenerate"),
        "{err}"
    );
}

#[test]
fn camera_inside_a_sphere_sees_the_closed_form() {
    // R = 2 around the camera. Surfaces are two-sided: the inside faces the viewer.
    let r = 2.0f64;
    for (light, attenuation) in [
        ([0.0f32; 3], [0.0f32, 0.0, 1.0]),
        ([0.0; 3], [1.0, 0.0, 0.0]),
        ([0.5, 0.3, -0.4], [0.0, 0.0, 1.0]),
    ] {
        let text = header(9, 7, 1, "center", [0.0; 3], [0.0, 0.0, -1.0])
            + &lambert("m", ALBEDO)
            + &common::sphere([0.0; 3], r as f32, "m")
            + &point("bulb", light, 1.0, [1.0; 3], attenuation);
        let scene = scene(&text);
        let basis = basis(&scene);
        assert_finite(basis.data.iter(), "inside");
        let l = glam::Vec3::from(light).as_dvec3();
        let [a0, a1, a2] = attenuation.map(|a| a as f64);
        for y in 0..7 {
            for x in 0..9 {
                let (_, d) = centre_ray(&scene, x, y);
                let p = d * r; // from the centre, the hit is at distance R along the ray
                let to_light = l - p;
                let dist = to_light.length();
                let cos = (-d).dot(to_light) / dist; // the normal faces the centre
                for c in 0..3 {
                    let got = basis.data[[0, y as usize, x as usize, c]] as f64;
                    let want = ALBEDO[c] as f64 / PI * cos / (a0 + a1 * dist + a2 * dist * dist);
                    // The hit point is reprojected onto the sphere (normalise: 2 roundings, × R:
                    // 1), so its distance from the light is within ~5u relative and its normal
                    // within ~3u of the f64 one; 1/d² doubles the distance's error; cos θ ≥ 0.6
                    // here, so its absolute error (≲ 6u) is ≤ 10u relative; the BRDF and
                    // products ≤ 4u: ≲ 24u; 1e-5 (≈ 170u) leaves the margin analytic.rs uses.
                    assert_rel(got, want, 1e-5, &format!("{light:?} ({x}, {y}) {c}"));
                }
            }
        }
    }
}

#[test]
fn one_by_one_images_render_relight_and_save() {
    // The single pixel's centre ray is the view axis: it hits the sphere at (0, 0, 1), where a
    // directional light along −z gives albedo/π exactly (to rounding), plus ambient and an
    // order-1 environment (inline SH, closed form) and its direction term.
    let env = "[environment]\nsh = [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.5]]\nshadows = false\n";
    let text = with_render(
        &header(1, 1, 1, "center", [0.0, 0.0, 4.0], [0.0; 3]),
        "sh_order = 1",
    ) + &lambert("m", ALBEDO)
        + &common::sphere([0.0; 3], 1.0, "m")
        + &directional("sun", [0.0, 0.0, -1.0], 1.0, [1.0; 3])
        + &ambient([0.1; 3])
        + env;
    let scene = scene(&text);
    let basis = basis(&scene);
    assert_eq!((basis.meta.width, basis.meta.height), (1, 1));
    assert_finite(basis.data.iter(), "1×1");
    for c in 0..3 {
        // f = albedo·(1/π) 1.5 roundings, cosθ = 1 exactly at (0, 0, 1), product 1: 4u.
        assert_rel(
            basis.data[[0, 0, 0, c]] as f64,
            ALBEDO[c] as f64 / PI,
            4.0 * U,
            "sun",
        );
    }
    let mut image = Image::new(1, 1);
    basis.relight_rig_into(&basis.rig, &mut image).unwrap();
    assert_finite(image.as_slice(), "relit 1×1");
    let dir = tempfile::tempdir().unwrap();
    for name in ["one.exr", "one.png"] {
        save_image(&image, &dir.path().join(name), 0.0).unwrap();
    }
    assert_eq!(read_exr_rgb(&dir.path().join("one.exr")).unwrap(), image);
    for precision in [Precision::F32, Precision::F16] {
        let path = dir.path().join(format!("basis_{precision:?}.exr"));
        basis.save(&path, precision).unwrap();
        let back = BasisSet::load(&path).unwrap();
        assert_eq!(back.terms, basis.terms);
        assert_finite(back.data.iter(), "read back");
    }

    // Extreme aspect ratios: 1×65 and 65×1 (odd: the middle pixel's centre is on the axis).
    for (w, h) in [(1, 65), (65, 1)] {
        let text = header(w, h, 1, "center", [0.0, 0.0, 4.0], [0.0; 3])
            + &lambert("m", ALBEDO)
            + &common::sphere([0.0; 3], 1.0, "m")
            + &directional("sun", [0.0, 0.0, -1.0], 1.0, [1.0; 3]);
        let thin = common::basis(&common::scene(&text));
        assert_finite(thin.data.iter(), &format!("{w}×{h}"));
        assert!(
            thin.data.iter().any(|&v| v > 0.0),
            "{w}×{h} sees the sphere"
        );
    }
}

#[test]
fn a_4096_square_basis_over_the_memory_budget_is_refused_before_rendering() {
    // 64 SH terms (order 7) plus the direction term's 4 floats: 4096² × (64·3 + 4) × 4 B =
    // 12.4 GiB (64 RGB terms + 6 direction-term floats per pixel), over relight::io::MEMORY_BUDGET (8 GiB).
    let sh = vec!["[0.0, 0.0, 0.0]"; 63].join(", ");
    let env = format!("[environment]\nsh = [[1.0, 1.0, 1.0], {sh}]\nshadows = false\n");
    let text = with_render(
        &header(4096, 4096, 1, "center", [0.0, 0.0, 4.0], [0.0; 3]),
        "sh_order = 7",
    ) + &lambert("m", ALBEDO)
        + &common::sphere([0.0; 3], 1.0, "m")
        + &env;
    let scene = scene(&text);
    let plan = Plan::new(&scene);
    assert_eq!(plan.terms.len(), 64);
    // Refused by the budget check, which runs before any allocation or work.
    let err = render_basis(&scene, &plan, &NoProgress)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(
            "a 4096×4096 basis of 64 terms needs 12.4 GiB, over the memory budget of 8 GiB"
        ),
        "{err}"
    );
    assert!(!err.contains('\n'));

    // The boundary: 43 point lights need 43·3·4·4096² B = 8.06 GiB, just over; 42 (7.88 GiB)
    // would fit, and 1 term (192 MiB) certainly — not rendered here (minutes at 4096²).
    let lights: String = (0..43)
        .map(|i| {
            point(
                &format!("l{i}"),
                [i as f32, 3.0, 2.0],
                1.0,
                [1.0; 3],
                [0.0, 0.0, 1.0],
            )
        })
        .collect();
    let text = header(4096, 4096, 1, "center", [0.0, 0.0, 4.0], [0.0; 3])
        + &lambert("m", ALBEDO)
        + &common::sphere([0.0; 3], 1.0, "m")
        + &lights;
    let many = common::scene(&text);
    let err = render_basis(&many, &Plan::new(&many), &NoProgress)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("43 terms needs 8.1 GiB, over the memory budget of 8 GiB"),
        "{err}"
    );
}
