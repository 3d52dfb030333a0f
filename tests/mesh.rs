//! Meshes from OBJ files and the notes' shading within polygons: flat, Gouraud (each term at the
//! vertices, interpolated) and Phong (normals interpolated).

mod common;
use common::*;
use glam::DVec3;
use relight::{BasisSet, Scene};
use std::f64::consts::PI;
use std::path::Path;

const W: u32 = 32;
const H: u32 = 24;
const ALBEDO: f32 = 0.6;

/// A 2×2 square in the plane y = 0, two triangles; `normals` is the `vn` line used for all four
/// vertices (or none), and `extra` is appended (e.g. a degenerate face).
fn square_obj(dir: &Path, name: &str, normals: Option<&str>, extra: &str) -> String {
    let mut obj = String::from("v -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\n");
    match normals {
        Some(n) => obj += &format!("{n}\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n"),
        None => obj += "f 1 2 3\nf 1 3 4\n",
    }
    obj += extra;
    std::fs::write(dir.join(name), obj).unwrap();
    name.to_string()
}

fn render(dir: &Path, shape: &str, light: &str) -> BasisSet {
    let text = header(W, H, 1, "center", [0.0, 2.0, 2.5], [0.0, 0.0, 0.0])
        + &lambert("m", [ALBEDO; 3])
        + shape
        + light;
    basis(&scene_in(&text, dir))
}

fn assert_close(a: &BasisSet, b: &BasisSet, what: &str) {
    for (i, (x, y)) in a.data.iter().zip(b.data.iter()).enumerate() {
        // Same plane, same light; hit points differ by f32 rounding of different primitives
        // (~1e-7 relative), which moves the value by a few 1e-7 relative.
        assert!(
            (x - y).abs() <= 1e-5 * x.abs().max(1e-3),
            "{what}: float {i}: {x} vs {y}"
        );
    }
}

#[test]
fn flat_mesh_matches_the_quad_primitive_in_every_shading_mode() {
    let dir = tempfile::tempdir().unwrap();
    let light = point("bulb", [0.3, 1.5, 0.2], 2.0, [1.0; 3], [0.0, 0.0, 1.0]);
    let reference = render(
        dir.path(),
        &quad([-1.0, 0.0, 1.0], [2.0, 0.0, 0.0], [0.0, 0.0, -2.0], "m"),
        &light,
    );
    let with_normals = square_obj(dir.path(), "n.obj", Some("vn 0 1 0"), "");
    let without = square_obj(dir.path(), "plain.obj", None, "");
    for shading in ["flat", "phong"] {
        for file in [&with_normals, &without] {
            assert_close(
                &render(dir.path(), &mesh(file, shading, "m"), &light),
                &reference,
                &format!("{file} {shading}"),
            );
        }
    }
    // Gouraud interpolates the vertex values: not the per-pixel image under a near point light.
    let gouraud = render(dir.path(), &mesh(&with_normals, "gouraud", "m"), &light);
    assert!(gouraud
        .data
        .iter()
        .zip(reference.data.iter())
        .any(|(a, b)| (a - b).abs() > 1e-3 * b));
}

/// The value at a Gouraud pixel is the barycentric blend of the closed form at the vertices.
#[test]
fn gouraud_interpolates_the_vertex_values() {
    let dir = tempfile::tempdir().unwrap();
    let file = square_obj(dir.path(), "g.obj", Some("vn 0 1 0"), "");
    let light_pos = DVec3::new(0.3, 1.5, 0.2);
    let basis = render(
        dir.path(),
        &mesh(&file, "gouraud", "m"),
        &point(
            "bulb",
            light_pos.as_vec3().to_array(),
            1.0,
            [1.0; 3],
            [0.0, 0.0, 1.0],
        ),
    );
    let scene: Scene = scene_in(
        &(header(W, H, 1, "center", [0.0, 2.0, 2.5], [0.0, 0.0, 0.0]) + &lambert("m", [ALBEDO; 3])),
        dir.path(),
    );
    let corners = [
        DVec3::new(-1.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, -1.0),
        DVec3::new(-1.0, 0.0, -1.0),
    ];
    let vertex_value = |p: DVec3| {
        let to_light = light_pos - p;
        let d = to_light.length();
        ALBEDO as f64 / PI * (to_light.y / d) / (d * d)
    };
    let mut checked = 0;
    for y in 0..H {
        for x in 0..W {
            let d = scene
                .camera
                .direction(x as f32 + 0.5, y as f32 + 0.5, W, H)
                .as_dvec3();
            let o = scene.camera.position.as_dvec3();
            let p = o + d * (-o.y / d.y);
            if p.x.abs() > 0.99 || p.z.abs() > 0.99 || (p.x + p.z).abs() < 0.01 {
                continue; // off the square, or within rounding of the diagonal between triangles
            }
            // The diagonal from (-1, 0, 1) to (1, 0, -1) is x + z = 0; triangle (0, 1, 2) lies on its + side.
            let [a, b, c] = if p.x + p.z > 0.0 {
                [0, 1, 2]
            } else {
                [0, 2, 3]
            }
            .map(|i| corners[i]);
            let area = (b - a).cross(c - a).y;
            let (wb, wc) = ((p - a).cross(c - a).y / area, (b - a).cross(p - a).y / area);
            let want =
                (1.0 - wb - wc) * vertex_value(a) + wb * vertex_value(b) + wc * vertex_value(c);
            let got = basis.term_image(0)[[y as usize, x as usize, 0]] as f64;
            // f32 barycentrics of the hit (~1e-7) times vertex values that differ by O(1).
            assert!(
                (got - want).abs() <= 1e-5 * want,
                "pixel ({x}, {y}): {got} vs {want}"
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} pixels");
}

#[test]
fn zero_length_normals_and_degenerate_faces_fall_back_to_the_face() {
    let dir = tempfile::tempdir().unwrap();
    let light = directional("sun", [0.2, -1.0, -0.3], 1.0, [1.0; 3]);
    let flat = render(
        dir.path(),
        &mesh(&square_obj(dir.path(), "f.obj", None, ""), "flat", "m"),
        &light,
    );
    // Zero-length vertex normals, plus a zero-area face (coincident vertices) and a sliver.
    let broken = square_obj(
        dir.path(),
        "z.obj",
        Some("vn 0 0 0"),
        "v 0 0.5 0\nf 5 5 5\nf 1 2 2\n",
    );
    for shading in ["phong", "gouraud"] {
        let b = render(dir.path(), &mesh(&broken, shading, "m"), &light);
        assert!(b.data.iter().all(|v| v.is_finite()));
        assert_close(&b, &flat, shading);
    }
}

/// Regression: Phong-shaded coarse meshes used to show the facets along the shadow terminator
/// (light behind a flat triangle but in front of its interpolated normal was cut off). Shadow
/// rays now start on the lifted surface (Hanika 2021), so where the smooth sphere is clearly
/// lit, the 80-triangle icosphere is lit too.
#[test]
fn phong_shaded_coarse_mesh_has_a_smooth_terminator() {
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
    let light = directional("side", [-1.0, 0.0, 0.0], 1.0, [1.0; 3]);
    let text = |shape: &str| {
        header(64, 64, 1, "center", [0.0, 0.0, 4.0], [0.0, 0.0, 0.0])
            + &lambert("m", [ALBEDO; 3])
            + shape
            + &light
            + &ambient([1.0; 3])
    };
    let smooth = basis(&scene_in(
        &text(&mesh("icosphere.obj", "phong", "m")),
        &meshes,
    ));
    let exact = basis(&scene_in(&text(&sphere([0.0; 3], 1.0, "m")), &meshes));
    let (mut near_terminator, mut dark) = (0, 0);
    let covered = smooth.term_image(1); // the ambient term is the albedo where the mesh is hit
    for ((s, e), a) in smooth
        .term_image(0)
        .iter()
        .zip(exact.term_image(0).iter())
        .zip(covered.iter())
    {
        // cosθ between 0.1 and 0.4 on the exact sphere: the band the facets used to cut.
        let cos = *e as f64 * PI / ALBEDO as f64;
        if *a > 0.0 && (0.1..0.4).contains(&cos) {
            near_terminator += 1;
            dark += (*s == 0.0) as usize;
        }
    }
    assert!(
        near_terminator > 100,
        "{near_terminator} pixels in the band"
    );
    assert_eq!(
        dark, 0,
        "{dark} of {near_terminator} clearly lit pixels are black on the smooth mesh"
    );
}
