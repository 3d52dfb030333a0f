//! glTF import: small files written here (JSON with the buffer embedded as a data URI, or a
//! separate `.bin`), checked for where transforms put vertices, how cameras and lights map,
//! the light units, that an imported mesh renders exactly as the same mesh from a scene file,
//! and one clear error (and no output file) for each kind of bad input.

mod common;

use base64::Engine;
use common::*;
use glam::{Mat4, Quat, Vec3};
use relight::geometry::ShapeGeometry;
use relight::light::LightKind;
use relight::scene::Units;
use relight::Scene;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// A unit right triangle in the z = 0 plane, normal +z.
const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// A glTF document with one mesh (`positions`, +z normals, `indices`) as mesh 0 and material 0
/// (dielectric, base colour [0.8, 0.6, 0.4], roughness 0.5); `edit` adds nodes, cameras,
/// lights. The buffer is embedded as base64.
fn document(positions: &[[f32; 3]], indices: &[u32], edit: impl FnOnce(&mut Value)) -> Value {
    let mut bytes = Vec::new();
    for p in positions {
        p.iter().for_each(|c| bytes.extend(c.to_le_bytes()));
    }
    let normals_at = bytes.len();
    for _ in positions {
        [0f32, 0.0, 1.0]
            .iter()
            .for_each(|c| bytes.extend(c.to_le_bytes()));
    }
    let indices_at = bytes.len();
    indices.iter().for_each(|i| bytes.extend(i.to_le_bytes()));
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in positions {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    let n = positions.len();
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "relight tests"},
        "buffers": [{"byteLength": bytes.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": normals_at},
            {"buffer": 0, "byteOffset": normals_at, "byteLength": indices_at - normals_at},
            {"buffer": 0, "byteOffset": indices_at, "byteLength": bytes.len() - indices_at},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5125, "count": indices.len(), "type": "SCALAR"},
        ],
        "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "clay", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.4, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5}}],
        "nodes": [],
        "scenes": [{"nodes": []}],
        "scene": 0,
    });
    edit(&mut doc);
    doc
}

/// Adds `node` as a root node of the scene; returns its index.
fn add_root(doc: &mut Value, node: Value) -> usize {
    let nodes = doc["nodes"].as_array_mut().unwrap();
    nodes.push(node);
    let i = nodes.len() - 1;
    doc["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!(i));
    i
}

fn camera_node(doc: &mut Value, name: &str, translation: [f32; 3], yfov: f32, aspect: f32) {
    let cameras = doc
        .as_object_mut()
        .unwrap()
        .entry("cameras")
        .or_insert(json!([]));
    cameras.as_array_mut().unwrap().push(json!({"type": "perspective", "perspective": {"yfov": yfov, "aspectRatio": aspect, "znear": 0.01}}));
    let index = cameras.as_array().unwrap().len() - 1;
    add_root(
        doc,
        json!({"name": name, "camera": index, "translation": translation}),
    );
}

fn lights(doc: &mut Value, lights: Value) {
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
}

fn write(dir: &Path, name: &str, doc: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(doc).unwrap()).unwrap();
    path
}

fn mesh_positions(scene: &Scene, i: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    match &scene.shapes[i].geometry {
        ShapeGeometry::Mesh { mesh, .. } => (mesh.positions.clone(), mesh.triangles.clone()),
        other => panic!("shape {i} is {other:?}"),
    }
}

/// A translated, rotated, scaled node lands where its matrix says; a child composes with its
/// parent; a negative scale flips the winding (so the face normal still follows the matrix).
#[test]
fn node_transforms_put_the_vertices_where_the_matrices_say() {
    let dir = tempfile::tempdir().unwrap();
    let rotation = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let doc = document(&TRIANGLE, &[0, 1, 2], |d| {
        camera_node(d, "cam", [0.0, 0.0, 5.0], 0.8, 1.0);
        let parent = add_root(
            d,
            json!({
                "name": "parent", "mesh": 0,
                "translation": [1.0, 2.0, 3.0], "rotation": rotation.to_array(), "scale": [2.0, 3.0, 0.5],
            }),
        );
        d["nodes"].as_array_mut().unwrap().push(json!({"name": "mirrored", "mesh": 0, "scale": [-1.0, 1.0, 1.0], "translation": [0.0, 0.0, -4.0]}));
        d["nodes"][parent]["children"] = json!([parent + 1]);
    });
    let scene = Scene::load(&write(dir.path(), "t.gltf", &doc)).unwrap();
    assert_eq!(scene.shapes.len(), 2);
    let parent = Mat4::from_scale_rotation_translation(
        Vec3::new(2.0, 3.0, 0.5),
        rotation,
        Vec3::new(1.0, 2.0, 3.0),
    );
    let child = parent
        * Mat4::from_scale_rotation_translation(
            Vec3::new(-1.0, 1.0, 1.0),
            Quat::IDENTITY,
            Vec3::new(0.0, 0.0, -4.0),
        );
    for (i, world) in [(0, parent), (1, child)] {
        let (positions, triangles) = mesh_positions(&scene, i);
        for (got, p) in positions.iter().zip(TRIANGLE) {
            let want = world.transform_point3(Vec3::from_array(p));
            // The same f32 products in another order: a few ulps of coordinates up to ~10.
            assert!(
                (*got - want).abs().max_element() < 1e-5,
                "shape {i}: {got} vs {want}"
            );
        }
        let expected = if i == 0 { [0, 1, 2] } else { [0, 2, 1] };
        assert_eq!(triangles, vec![expected], "shape {i}");
    }
}

#[test]
fn cameras_map_to_the_pinhole_and_set_the_aspect() {
    let dir = tempfile::tempdir().unwrap();
    let doc = document(&TRIANGLE, &[0, 1, 2], |d| {
        add_root(d, json!({"mesh": 0}));
        camera_node(d, "front", [0.0, 1.0, 5.0], 0.6, 1.5);
        camera_node(d, "side", [5.0, 0.0, 0.0], 0.9, 1.0);
        let last = d["nodes"].as_array().unwrap().len() - 1;
        // Turned 90° about +y: its −z view axis becomes −x.
        d["nodes"][last]["rotation"] =
            json!(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2).to_array());
    });
    let path = write(dir.path(), "c.gltf", &doc);
    let scene = Scene::load(&path).unwrap();
    assert_eq!(scene.camera.position, Vec3::new(0.0, 1.0, 5.0));
    assert_eq!(scene.camera.forward, -Vec3::Z);
    assert_eq!(scene.camera.up, Vec3::Y);
    assert!((scene.camera.tan_half_fov - 0.3f32.tan()).abs() < 1e-6);
    assert_eq!((scene.render.width, scene.render.height), (720, 480));
    let side = Scene::from_gltf(&path, Some("side"), Units::Photometric).unwrap();
    assert!(
        (side.camera.forward - -Vec3::X).abs().max_element() < 1e-6,
        "{}",
        side.camera.forward
    );
    assert_eq!((side.render.width, side.render.height), (480, 480));
    let e = Scene::from_gltf(&path, Some("top"), Units::Photometric)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("has no camera named 'top' (cameras: front, side)"),
        "{e}"
    );
}

/// Point and spot lights in candela, directional in lux: ÷ 683 into W/sr and W/m² (or as
/// they are with `units = "raw"`); position and direction from the node; the cone, the range;
/// names made layer names and unique.
#[test]
fn punctual_lights_map_with_their_units() {
    let dir = tempfile::tempdir().unwrap();
    let doc = document(&TRIANGLE, &[0, 1, 2], |d| {
        add_root(d, json!({"mesh": 0}));
        camera_node(d, "cam", [0.0, 0.0, 5.0], 0.8, 1.0);
        lights(
            d,
            json!([
                {"type": "point", "intensity": 683.0, "color": [1.0, 0.5, 0.25], "range": 7.5},
                {"type": "directional", "intensity": 1366.0},
                {"type": "spot", "intensity": 68.3, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
            ]),
        );
        let tilt = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2); // −z turns to −y
        add_root(
            d,
            json!({"name": "Key Light", "translation": [1.0, 2.0, 3.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}),
        );
        add_root(
            d,
            json!({"name": "sun", "rotation": tilt.to_array(), "extensions": {"KHR_lights_punctual": {"light": 1}}}),
        );
        add_root(
            d,
            json!({"name": "Key Light", "translation": [0.0, 4.0, 0.0], "rotation": tilt.to_array(), "extensions": {"KHR_lights_punctual": {"light": 2}}}),
        );
    });
    let path = write(dir.path(), "l.gltf", &doc);
    let scene = Scene::load(&path).unwrap();
    let names: Vec<_> = scene.lights.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["Key_Light", "sun", "Key_Light_2"]);
    let [key, sun, spot] = &scene.lights[..] else {
        panic!()
    };
    assert_eq!(key.intensity, 683.0 / 683.0);
    assert_eq!(key.color, Vec3::new(1.0, 0.5, 0.25));
    assert_eq!(
        key.kind,
        LightKind::Point {
            position: Vec3::new(1.0, 2.0, 3.0),
            attenuation: [0.0, 0.0, 1.0],
            range: Some(7.5)
        }
    );
    assert_eq!(sun.intensity, 1366.0 / 683.0);
    let LightKind::Directional { direction } = sun.kind else {
        panic!("{:?}", sun.kind)
    };
    assert!(
        (direction - -Vec3::Y).abs().max_element() < 1e-6,
        "{direction}"
    );
    assert_eq!(spot.intensity, 68.3 / 683.0);
    let LightKind::Spot {
        position,
        cone,
        range,
        ..
    } = spot.kind
    else {
        panic!("{:?}", spot.kind)
    };
    assert_eq!((position, range), (Vec3::new(0.0, 4.0, 0.0), None));
    // Angles in radians, converted to degrees and back: a few ulps.
    assert!(
        (cone.cos_inner - 0.2f32.cos()).abs() < 1e-6
            && (cone.cos_outer - 0.5f32.cos()).abs() < 1e-6
    );
    let raw = Scene::from_gltf(&path, None, Units::Raw).unwrap();
    assert_eq!(raw.lights[0].intensity, 683.0);
    assert!(
        scene.notes[0].contains("light units photometric (candela and lux ÷ 683 lm/W)"),
        "{:?}",
        scene.notes
    );
}

/// The same triangles from a glTF file and from an OBJ in a scene file, with the glTF
/// material written out as `gltf_pbr`: the basis images are identical, bit for bit.
#[test]
fn an_imported_mesh_renders_exactly_as_the_same_mesh_from_a_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let quad = [
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let doc = document(&quad, &[0, 2, 1, 0, 3, 2], |d| {
        add_root(d, json!({"mesh": 0}));
        lights(d, json!([{"type": "point", "intensity": 3415.0}]));
        add_root(
            d,
            json!({"name": "bulb", "translation": [0.5, 0.25, 2.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}),
        );
    });
    write(dir.path(), "quad.gltf", &doc);
    let mut obj = String::new();
    for p in quad {
        obj += &format!("v {:?} {:?} {:?}\nvn 0.0 0.0 1.0\n", p[0], p[1], p[2]);
    }
    obj += "f 1//1 3//3 2//2\nf 1//1 4//4 3//3\n";
    std::fs::write(dir.path().join("quad.obj"), obj).unwrap();
    let head = header(24, 18, 2, "sobol", [0.0, 0.0, 4.0], [0.0, 0.0, 0.0]);
    let imported = scene_in(
        &(head.clone() + "[[shape]]\ntype = \"gltf\"\nfile = \"quad.gltf\"\n"),
        dir.path(),
    );
    let written = scene_in(
        &(head + "[[material]]\nname = \"clay\"\ntype = \"gltf_pbr\"\nbase_color = [0.8, 0.6, 0.4]\nmetallic = 0.0\n\
                   roughness = 0.5\n\n"
            + &mesh("quad.obj", "phong", "clay")
            + &point("bulb", [0.5, 0.25, 2.0], 5.0, [1.0; 3], [0.0, 0.0, 1.0])),
        dir.path(),
    );
    assert_eq!(imported.lights[0].intensity, 5.0, "3415 cd ÷ 683");
    assert_eq!(imported.materials[0].model, written.materials[0].model);
    let (a, b) = (basis(&imported), basis(&written));
    assert!(a.data.iter().any(|v| *v > 0.0));
    assert_eq!(a.data, b.data);
}

/// A scene file around a glTF: its camera when it has none, a [[material]] of the same name
/// replaces the file's, its own lights join the file's.
#[test]
fn a_scene_file_overrides_what_it_names() {
    let dir = tempfile::tempdir().unwrap();
    let doc = document(&TRIANGLE, &[0, 1, 2], |d| {
        add_root(d, json!({"mesh": 0}));
        camera_node(d, "cam", [0.0, 0.5, 4.0], 0.7, 1.0);
        lights(d, json!([{"type": "point", "intensity": 683.0}]));
        add_root(
            d,
            json!({"name": "key", "translation": [0.0, 3.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}),
        );
    });
    write(dir.path(), "s.gltf", &doc);
    let text = "[render]\nwidth = 16\nheight = 16\nspp = 1\n\n".to_string()
        + &lambert("clay", [0.2, 0.2, 0.2])
        + "[[shape]]\ntype = \"gltf\"\nfile = \"s.gltf\"\ncamera = \"cam\"\n\n"
        + &point("key", [1.0, 1.0, 1.0], 2.0, [1.0; 3], [0.0, 0.0, 1.0]);
    let scene = scene_in(&text, dir.path());
    assert_eq!(scene.camera.position, Vec3::new(0.0, 0.5, 4.0));
    assert_eq!(scene.materials.len(), 1, "the file's 'clay' is the scene's");
    assert!(matches!(
        scene.materials[0].model,
        relight::material::Material::Lambert(_)
    ));
    let names: Vec<_> = scene.lights.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["key", "key_2"]);
    let e = Scene::from_toml(
        &text.replace("camera = \"cam\"", "camera = \"top\""),
        "s.toml",
        dir.path(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`shape[0].camera`: s.gltf: has no camera named 'top' (cameras: cam)"),
        "{e}"
    );
}

/// Bad files: one clear error each, naming the problem, and `relight render` leaves no file.
#[test]
fn bad_gltf_files_are_one_clear_error_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let base = |edit: &dyn Fn(&mut Value)| {
        document(&TRIANGLE, &[0, 1, 2], |d| {
            add_root(d, json!({"mesh": 0}));
            camera_node(d, "cam", [0.0, 0.0, 5.0], 0.8, 1.0);
            edit(d);
        })
    };
    let cases: Vec<(&str, Value, &str)> = vec![
        (
            "missing_buffer",
            base(&|d| d["buffers"][0]["uri"] = json!("gone.bin")),
            "cannot read a buffer",
        ),
        (
            "vec2_positions",
            base(&|d| d["accessors"][0]["type"] = json!("VEC2")),
            "mesh 'tri' primitive 0: POSITION is a Vec2 of F32, not a Vec3 of F32",
        ),
        (
            "u8_positions",
            base(&|d| d["accessors"][0]["componentType"] = json!(5121)),
            "POSITION is a Vec3 of U8",
        ),
        (
            "too_many",
            base(&|d| d["accessors"][0]["count"] = json!(30)),
            "30 elements need 360 bytes of a 36-byte buffer view",
        ),
        (
            "required_extension",
            base(&|d| {
                d["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
                d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
            }),
            "extensionsRequired[0] = \"KHR_draco_mesh_compression\": Unsupported extension",
        ),
        (
            "lines",
            base(&|d| d["meshes"][0]["primitives"][0]["mode"] = json!(1)),
            "mesh 'tri' primitive 0: mode Lines is not supported (only triangles)",
        ),
        (
            "no_camera",
            base(&|d| {
                d["nodes"].as_array_mut().unwrap().truncate(1);
                d["scenes"][0]["nodes"] = json!([0]);
            }),
            "has no camera: add a [camera] table",
        ),
        (
            "texture_transform",
            base(&|d| {
                let png = format!("data:image/png;base64,{}", png_2x2([[9, 9, 9]; 4]));
                d["images"] = json!([{"uri": png}]);
                d["textures"] = json!([{"source": 0}]);
                d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] =
                    json!({"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.5, "x"]}}});
            }),
            "material 'clay': baseColorTexture: KHR_texture_transform.offset is not a finite number",
        ),
        (
            "short_buffer",
            base(&|d| d["buffers"][0]["byteLength"] = json!(1 << 20)),
            "cannot read a buffer",
        ),
    ];
    for (name, doc, needle) in cases {
        let path = write(dir.path(), &format!("{name}.gltf"), &doc);
        let e = Scene::load(&path).unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{name}: {e}");
        let out = dir.path().join(format!("{name}.exr"));
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_relight"))
            .args([
                "render".as_ref(),
                path.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
            ])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{name}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.lines().count() == 1,
            "{name}: {stderr}"
        );
        assert!(!out.exists(), "{name}: no output file");
    }
    assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp")));
}

/// A 2×2 RGB PNG of `texels` (row-major, top row first), base64.
fn png_2x2(texels: [[u8; 3]; 4]) -> String {
    let image = image::RgbImage::from_fn(2, 2, |x, y| image::Rgb(texels[(y * 2 + x) as usize]));
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, image::ImageFormat::Png).unwrap();
    base64::engine::general_purpose::STANDARD.encode(bytes.into_inner())
}

/// The quad of the texture tests: z = 0, ±1, facing +z, wound counter-clockwise.
const QUAD: [[f32; 3]; 4] = [
    [-1.0, -1.0, 0.0],
    [1.0, -1.0, 0.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
];

/// Adds `values` (floats, `kind` "VEC2", "VEC4", …) as a new buffer, view and accessor; returns
/// the accessor's index.
fn push_accessor(d: &mut Value, values: &[f32], count: usize, kind: &str) -> usize {
    let bytes: Vec<u8> = values.iter().flat_map(|c| c.to_le_bytes()).collect();
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    let buffers = d["buffers"].as_array_mut().unwrap();
    buffers.push(json!({"byteLength": bytes.len(), "uri": uri}));
    let buffer = buffers.len() - 1;
    let views = d["bufferViews"].as_array_mut().unwrap();
    views.push(json!({"buffer": buffer, "byteLength": bytes.len()}));
    let view = views.len() - 1;
    let accessors = d["accessors"].as_array_mut().unwrap();
    accessors
        .push(json!({"bufferView": view, "componentType": 5126, "count": count, "type": kind}));
    accessors.len() - 1
}

/// [`QUAD`] as a document with UVs (u along +x, v down the image, i.e. along −y) and the 2×2
/// images `maps` as textures 0, 1, … (nearest filtering, repeat); `edit` then sets the material
/// and nodes.
fn quad_document(maps: &[[[u8; 3]; 4]], edit: impl FnOnce(&mut Value)) -> Value {
    document(&QUAD, &[0, 1, 2, 0, 2, 3], |d| {
        let uvs = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let uv = push_accessor(d, &uvs, 4, "VEC2");
        d["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(uv);
        d["samplers"] = json!([{"magFilter": 9728, "minFilter": 9728}]);
        let images: Vec<Value> = maps
            .iter()
            .map(|t| json!({"uri": format!("data:image/png;base64,{}", png_2x2(*t))}))
            .collect();
        let textures: Vec<Value> = (0..maps.len())
            .map(|i| json!({"source": i, "sampler": 0}))
            .collect();
        d["images"] = json!(images);
        d["textures"] = json!(textures);
        edit(d);
    })
}

/// Which texel of a 2×2 map (row-major, top row first) lies under the z = 0 plane point of
/// pixel (x, y), or None off the quad or within 0.05 of a texel edge.
fn texel_under(scene: &Scene, x: u32, y: u32) -> Option<usize> {
    let (w, h) = (scene.render.width, scene.render.height);
    let d = scene
        .camera
        .direction(x as f32 + 0.5, y as f32 + 0.5, w, h)
        .as_dvec3();
    let o = scene.camera.position.as_dvec3();
    let p = o + d * (-o.z / d.z);
    let away = p.x.abs() > 0.95 || p.y.abs() > 0.95 || p.x.abs() < 0.05 || p.y.abs() < 0.05;
    (!away).then(|| (if p.y > 0.0 { 0 } else { 2 }) + usize::from(p.x > 0.0))
}

/// [`QUAD`] facing a camera at (0, 0, 4), with the 2×2 textures `maps` (each a material
/// texture slot, its texels, and extra keys for its textureInfo), under unit ambient light:
/// the ambient term's basis image, and the texel index under each pixel ([`texel_under`]).
fn textured_quad(
    maps: &[(&str, [[u8; 3]; 4], Value)],
    material: Value,
) -> (ndarray::Array3<f32>, Vec<Vec<Option<usize>>>) {
    let dir = tempfile::tempdir().unwrap();
    let texels: Vec<_> = maps.iter().map(|m| m.1).collect();
    let doc = quad_document(&texels, |d| {
        add_root(d, json!({"mesh": 0}));
        d["materials"][0]["pbrMetallicRoughness"] = material;
        for (i, (slot, _, extra)) in maps.iter().enumerate() {
            let mut info = json!({"index": i});
            for (k, v) in extra.as_object().unwrap() {
                info[k] = v.clone();
            }
            d["materials"][0]["pbrMetallicRoughness"][*slot] = info;
        }
    });
    write(dir.path(), "tex.gltf", &doc);
    let (w, h) = (40u32, 40u32);
    let text = header(w, h, 1, "center", [0.0, 0.0, 4.0], [0.0, 0.0, 0.0])
        + "[[shape]]\ntype = \"gltf\"\nfile = \"tex.gltf\"\n\n"
        + &ambient([1.0, 1.0, 1.0]);
    let scene = scene_in(&text, dir.path());
    let image = basis(&scene).term_image(0).to_owned();
    let texel = (0..h)
        .map(|y| (0..w).map(|x| texel_under(&scene, x, y)).collect())
        .collect();
    (image, texel)
}

/// A textured quad under unit ambient light: every pixel is the ambient albedo of the
/// material whose base colour is the texel under it, sRGB-decoded (nearest filtering, pixels
/// away from texel edges; the texture's v runs down the image, as glTF's).
#[test]
fn a_textured_quad_shows_the_texels_linear_values_times_the_closed_form() {
    use relight::material::Brdf;
    let texels: [[u8; 3]; 4] = [[200, 50, 10], [10, 200, 50], [50, 10, 200], [128, 128, 128]];
    let material = json!({"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5});
    let (image, under) = textured_quad(&[("baseColorTexture", texels, json!({}))], material);
    let decode = |c: u8| {
        let v = c as f64 / 255.0;
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    let mut checked = [0; 4];
    for (y, row) in under.iter().enumerate() {
        for (x, texel) in row.iter().enumerate() {
            let Some(texel) = *texel else { continue };
            let base = Vec3::from_array(texels[texel].map(|c| decode(c) as f32));
            let want = relight::material::metallic_roughness(base, 0.0, 0.5).ambient_albedo();
            // (1 − m)(1 − 0.04)·c, the diffuse part at normal incidence.
            assert_eq!(want, (base.as_dvec3() * (1.0 - 0.04)).as_vec3());
            for c in 0..3 {
                let got = image[[y, x, c]];
                // f32 powf against the f64 curve: a few ulps of the decoded value, carried
                // linearly into the albedo.
                assert!(
                    (got - want[c]).abs() <= 2e-6 * want[c].max(1e-3),
                    "pixel ({x}, {y}) channel {c}: {got} vs {}",
                    want[c]
                );
            }
            checked[texel] += 1;
        }
    }
    assert!(checked.iter().all(|&n| n > 20), "{checked:?}");
}

/// A metallic–roughness texture (blue: metallic, green: roughness, linear, not sRGB) times the
/// factors: under ambient light each pixel is (1 − metallic)(1 − 0.04)·base, with metallic the
/// texel's blue / 255.
#[test]
fn a_metallic_roughness_texture_sets_metallic_per_texel() {
    let texels: [[u8; 3]; 4] = [[0, 255, 0], [0, 128, 255], [0, 64, 128], [0, 200, 51]];
    let base = Vec3::new(0.8, 0.6, 0.4);
    let material = json!({"baseColorFactor": [0.8, 0.6, 0.4, 1.0], "metallicFactor": 1.0, "roughnessFactor": 1.0});
    let (image, under) =
        textured_quad(&[("metallicRoughnessTexture", texels, json!({}))], material);
    let mut checked = [0; 4];
    for (y, row) in under.iter().enumerate() {
        for (x, texel) in row.iter().enumerate() {
            let Some(texel) = *texel else { continue };
            let metallic = texels[texel][2] as f64 / 255.0;
            for c in 0..3 {
                let want = (1.0 - metallic) * 0.96 * base[c] as f64;
                let got = image[[y, x, c]] as f64;
                // f32 products of a byte/255: a few ulps.
                assert!(
                    (got - want).abs() <= 1e-6 * want.max(1e-3),
                    "pixel ({x}, {y}) channel {c}: {got} vs {want}"
                );
            }
            checked[texel] += 1;
        }
    }
    assert!(checked.iter().all(|&n| n > 20), "{checked:?}");
}

/// A normal map bends the shading normal as glTF says: `normalize(x·T + y·B + z·N)` with
/// `(x, y, z) = (2·texel/255 − 1)·(scale, scale, 1)` and `B = w·(N × T)`. [`QUAD`] under a
/// directional light, its material replaced by a Lambertian one (the map stays with the mesh):
/// every pixel is `ρ/π · (n·l)` for the bent n. Cases: MikkTSpace tangents (u along +x, so
/// T = +x and B = +y, "green up" being image-up), a red and a green tilt, the map's `scale`, a
/// `TANGENT` attribute along +y (then B = −x), and a mirroring node (x → −x: T = −x, w flips,
/// B stays +y).
#[test]
fn a_normal_map_bends_the_normal_as_the_closed_form() {
    let (red, green) = ([204u8, 128, 230], [128u8, 204, 230]);
    let decode = |t: [u8; 3]| Vec3::from_array(t.map(|c| 2.0 * c as f32 / 255.0 - 1.0)).as_dvec3();
    type Frame = [glam::DVec3; 3]; // T, B, N
                                   // name, texel, the map's scale, a TANGENT for every vertex, the node, the expected frame
    type Case = (&'static str, [u8; 3], f32, Option<[f32; 4]>, Value, Frame);
    let (x, y, z) = (glam::DVec3::X, glam::DVec3::Y, glam::DVec3::Z);
    let cases: Vec<Case> = vec![
        ("mikktspace, red", red, 1.0, None, json!({}), [x, y, z]),
        ("mikktspace, green", green, 1.0, None, json!({}), [x, y, z]),
        ("scale 0.5", red, 0.5, None, json!({}), [x, y, z]),
        (
            "TANGENT +y",
            red,
            1.0,
            Some([0.0, 1.0, 0.0, 1.0]),
            json!({}),
            [y, -x, z],
        ),
        (
            "mirrored node",
            red,
            1.0,
            None,
            json!({"scale": [-1.0, 1.0, 1.0]}),
            [-x, y, z],
        ),
    ];
    let light = Vec3::new(1.0, 0.7, 1.5).normalize(); // towards the light
    let albedo = 0.5f64;
    for (name, texel, scale, tangent, node, [t, b, n]) in cases {
        let dir = tempfile::tempdir().unwrap();
        let doc = quad_document(&[[texel; 4]], |d| {
            let mut node = node.clone();
            node["mesh"] = json!(0);
            add_root(d, node);
            d["materials"][0]["normalTexture"] = json!({"index": 0, "scale": scale});
            if let Some(t) = tangent {
                let values: Vec<f32> = (0..4).flat_map(|_| t).collect();
                let a = push_accessor(d, &values, 4, "VEC4");
                d["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = json!(a);
            }
        });
        write(dir.path(), "bumps.gltf", &doc);
        let text = header(32, 32, 2, "center", [0.0, 0.0, 4.0], [0.0, 0.0, 0.0])
            + &lambert("clay", [albedo as f32; 3])
            + "[[shape]]\ntype = \"gltf\"\nfile = \"bumps.gltf\"\n\n"
            + &directional("sun", (-light).to_array(), 1.0, [1.0; 3]);
        let scene = scene_in(&text, dir.path());
        let image = basis(&scene).term_image(0).to_owned();
        let local = decode(texel) * glam::DVec3::new(scale as f64, scale as f64, 1.0);
        let bent = (t * local.x + b * local.y + n * local.z).normalize();
        let want = albedo / std::f64::consts::PI * bent.dot(light.as_dvec3());
        let flat = albedo / std::f64::consts::PI * light.z as f64;
        assert!(
            (want - flat).abs() > 0.02 * flat,
            "{name}: the case must tell"
        );
        let mut checked = 0;
        for py in 0..32 {
            for px in 0..32 {
                if texel_under(&scene, px, py).is_none() {
                    continue;
                }
                let got = image[[py as usize, px as usize, 0]] as f64;
                // The chain (texel decode, frame, normalise, dot, ρ/π) is ~30 f32 roundings
                // of ≤ 2⁻²⁴ each, and MikkTSpace's f32 tangent is unit to ~1e-7: ≤ 4e-6.
                assert!(
                    (got - want).abs() <= 4e-6 * want,
                    "{name}: pixel ({px}, {py}): {got} vs {want}"
                );
                checked += 1;
            }
        }
        assert!(checked > 200, "{name}: {checked} pixels");
    }
}

/// `KHR_texture_transform` places a texture: an offset of half the texture moves every texel
/// one column over (repeat), and a rotation of 90° turns (u, v) to (v, −u), so the texel at
/// (column c, row r) shows the one at (column r, row 1 − c).
#[test]
fn a_texture_transform_moves_the_lookup() {
    use relight::material::Brdf;
    let texels: [[u8; 3]; 4] = [[200, 50, 10], [10, 200, 50], [50, 10, 200], [128, 128, 128]];
    let material = json!({"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5});
    // The texel shown at (column, row) of the quad.
    type Shown = fn(usize, usize) -> usize;
    let cases: Vec<(&str, Value, Shown)> = vec![
        ("offset", json!({"offset": [0.5, 0.0]}), |c, r| {
            r * 2 + (1 - c)
        }),
        (
            "rotation",
            json!({"rotation": std::f32::consts::FRAC_PI_2}),
            |c, r| (1 - c) * 2 + r,
        ),
        ("none", json!({}), |c, r| r * 2 + c),
    ];
    for (name, transform, shown) in cases {
        let extra = json!({"extensions": {"KHR_texture_transform": transform}});
        let (image, under) =
            textured_quad(&[("baseColorTexture", texels, extra)], material.clone());
        let mut checked = 0;
        for (y, row) in under.iter().enumerate() {
            for (x, texel) in row.iter().enumerate() {
                let Some(texel) = *texel else { continue };
                let source = shown(texel % 2, texel / 2);
                // The ambient albedo of the sRGB-decoded source texel, to f32 rounding.
                let decoded = texels[source].map(|c| {
                    let v = c as f32 / 255.0;
                    if v <= 0.04045 {
                        v / 12.92
                    } else {
                        ((v + 0.055) / 1.055).powf(2.4)
                    }
                });
                let want =
                    relight::material::metallic_roughness(Vec3::from_array(decoded), 0.0, 0.5)
                        .ambient_albedo();
                let got = Vec3::new(image[[y, x, 0]], image[[y, x, 1]], image[[y, x, 2]]);
                assert!(
                    (got - want).abs().max_element() <= 1e-6 * want.max_element(),
                    "{name}: pixel ({x}, {y}) under texel {texel}: {got} vs {want} (texel {source})"
                );
                checked += 1;
            }
        }
        assert!(checked > 80, "{name}: {checked}");
    }
}

/// `--camera NAME` reaches the file for `render`, `direct` and `trade`: a camera of aspect 2
/// gives a 960×480 basis, and a name the file lacks is one error listing the cameras.
#[test]
fn the_camera_flag_picks_a_camera_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let doc = document(&TRIANGLE, &[0, 1, 2], |d| {
        add_root(d, json!({"mesh": 0}));
        camera_node(d, "square", [0.3, 0.3, 3.0], 0.8, 1.0);
        camera_node(d, "wide", [0.3, 0.3, 3.0], 0.8, 2.0);
        lights(d, json!([{"type": "directional", "intensity": 683.0}]));
        add_root(
            d,
            json!({"name": "sun", "extensions": {"KHR_lights_punctual": {"light": 0}}}),
        );
    });
    let path = write(dir.path(), "two.gltf", &doc);
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_relight"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap()
    };
    let out = run(&[
        "render", "two.gltf", "-o", "wide.exr", "--camera", "wide", "--spp", "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let basis = relight::BasisSet::load(&dir.path().join("wide.exr")).unwrap();
    assert_eq!((basis.meta.width, basis.meta.height), (960, 480));
    assert_eq!(
        Scene::load(&path).unwrap().render.width,
        480,
        "the first camera by default"
    );
    for command in [
        vec!["render", "two.gltf", "-o", "x.exr"],
        vec!["direct", "two.gltf", "-o", "x.png"],
        vec!["trade", "two.gltf", "-o", "t"],
    ] {
        let mut args = command.clone();
        args.extend(["--camera", "tall"]);
        let out = run(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{command:?}: {stderr}");
        assert!(
            stderr.contains("has no camera named 'tall' (cameras: square, wide)")
                && stderr.lines().count() == 1,
            "{command:?}: {stderr}"
        );
    }
    assert!(!dir.path().join("x.exr").exists() && !dir.path().join("t").exists());
}

/// A GLB's JSON edited by `edit`, its binary chunk kept: the container rebuilt (12-byte
/// header, the JSON chunk padded with spaces to 4 bytes, the BIN chunk).
fn edit_glb(bytes: &[u8], edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let mut doc: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    edit(&mut doc);
    let mut json = serde_json::to_vec(&doc).unwrap();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let rest = &bytes[20 + json_len..]; // the BIN chunk, header included
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + json.len() + rest.len()) as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&json);
    out.extend(rest);
    out
}

/// relight's MikkTSpace (bevy_mikktspace, v flipped for glTF's UVs) against Blender's own:
/// `tests/data/gltf/tangents.glb` (`tools/blender_scenes.py --test-data`) holds a smooth UV
/// sphere and a quad with mirrored UVs with the TANGENTs Blender 4.2 computed and exported.
/// The same file without them makes relight generate its own: every corner's tangent agrees
/// in sign and in direction to 3e-4. The bound: Blender's exporter rounds normals and tangents
/// to 4 decimals (`ROUNDING_DIGIT`), so the exported tangent is off by ≤ 5e-5 per component,
/// ≤ 8.7e-5 in length, ≤ 1.8e-4 once normalised; relight's MikkTSpace runs on the rounded
/// normals, which tilt its tangent plane by about as much again (≤ 8.7e-5 → 3e-4 in all).
/// Measured worst: 6.0e-5. A flipped v or bitangent sign is off by order 1.
#[test]
fn mikktspace_tangents_match_the_ones_blender_exports() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf/tangents.glb");
    let bytes = std::fs::read(&path).unwrap();
    let stripped = edit_glb(&bytes, |doc| {
        for mesh in doc["meshes"].as_array_mut().unwrap() {
            for p in mesh["primitives"].as_array_mut().unwrap() {
                assert!(p["attributes"]
                    .as_object_mut()
                    .unwrap()
                    .remove("TANGENT")
                    .is_some());
            }
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let generated_path = dir.path().join("generated.glb");
    std::fs::write(&generated_path, stripped).unwrap();
    let given = Scene::load(&path).unwrap();
    let generated = Scene::load(&generated_path).unwrap();
    let tangents = |scene: &Scene| -> Vec<Vec<[glam::Vec4; 3]>> {
        scene
            .shapes
            .iter()
            .map(|s| match &s.geometry {
                ShapeGeometry::Mesh { mesh, .. } => mesh.tangents.clone(),
                other => panic!("{other:?}"),
            })
            .collect()
    };
    let (a, b) = (tangents(&given), tangents(&generated));
    assert_eq!(a.len(), 2);
    let (mut corners, mut worst, mut mirrored) = (0, 0f32, 0);
    for (mesh_a, mesh_b) in a.iter().zip(&b) {
        assert_eq!(mesh_a.len(), mesh_b.len());
        for (ta, tb) in mesh_a.iter().flatten().zip(mesh_b.iter().flatten()) {
            assert_eq!(ta.w, tb.w, "{ta} vs {tb}");
            let d = (ta.truncate().normalize() - tb.truncate().normalize()).length();
            worst = worst.max(d);
            corners += 1;
            mirrored += usize::from(ta.w < 0.0);
        }
    }
    assert!(worst <= 3e-4, "worst corner differs by {worst}");
    assert!(
        corners > 2000 && mirrored == 6,
        "{corners} corners, {mirrored} mirrored"
    );
}

/// A scene file that takes its camera from a glTF file takes the camera's aspect ratio too:
/// 480 high without a size, the other side from the aspect when one is given, both as given
/// when both are (and a [camera] of its own leaves the size alone).
#[test]
fn a_wrapped_gltf_camera_sets_the_image_aspect() {
    let dir = tempfile::tempdir().unwrap();
    let doc = document(&TRIANGLE, &[0, 1, 2], |d| {
        add_root(d, json!({"mesh": 0}));
        camera_node(d, "wide", [0.3, 0.3, 3.0], 0.8, 2.0);
    });
    write(dir.path(), "w.gltf", &doc);
    let shape = "[[shape]]\ntype = \"gltf\"\nfile = \"w.gltf\"\n\n";
    let size = |render: &str| {
        let scene = scene_in(&(render.to_string() + shape), dir.path());
        (scene.render.width, scene.render.height)
    };
    assert_eq!(size(""), (960, 480));
    assert_eq!(size("[render]\nheight = 100\n\n"), (200, 100));
    assert_eq!(
        size("[render]\nwidth = 101\n\n"),
        (101, 51),
        "50.5 rounds up"
    );
    assert_eq!(size("[render]\nwidth = 30\nheight = 40\n\n"), (30, 40));
    let own_camera = "[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\n\n";
    assert_eq!(
        size(own_camera),
        (256, 256),
        "the default size with a [camera]"
    );
}

/// An emissive material (`emissiveFactor` × `KHR_materials_emissive_strength`) makes its
/// primitive a mesh light named after the material: radiance the largest channel, colour the
/// factor over it; the camera sees the surface at unit radiance in that light's term (a flat
/// emitter does not light itself), and the surface still reflects other light.
#[test]
fn an_emissive_material_is_a_mesh_light() {
    let dir = tempfile::tempdir().unwrap();
    let doc = document(&QUAD, &[0, 1, 2, 0, 2, 3], |d| {
        add_root(d, json!({"mesh": 0}));
        d["materials"][0]["name"] = json!("glow");
        d["materials"][0]["emissiveFactor"] = json!([1.0, 0.5, 0.25]);
        d["materials"][0]["extensions"] =
            json!({"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}});
        d["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
    });
    write(dir.path(), "glow.gltf", &doc);
    let text = header(8, 8, 4, "sobol", [0.0, 0.0, 4.0], [0.0, 0.0, 0.0])
        + "[[shape]]\ntype = \"gltf\"\nfile = \"glow.gltf\"\n\n"
        + &ambient([1.0, 1.0, 1.0]);
    let scene = scene_in(&text, dir.path());
    let glow = &scene.lights[0];
    assert_eq!(glow.name, "glow");
    assert_eq!(
        (glow.intensity, glow.color),
        (2.0, Vec3::new(1.0, 0.5, 0.25))
    );
    assert_eq!(glow.kind.type_name(), "mesh");
    assert!(
        scene.notes.iter().all(|n| !n.contains("emission")),
        "{:?}",
        scene.notes
    );
    let b = basis(&scene);
    // The quad faces +z, the camera: its term is 1 (emission only) where the quad is.
    assert_eq!(b.term_image(0)[[4, 4, 0]], 1.0);
    // The ambient term still sees its material: (1 − 0.04)·base colour.
    assert!((b.term_image(1)[[4, 4, 0]] - 0.96 * 0.8).abs() < 1e-6);
}
