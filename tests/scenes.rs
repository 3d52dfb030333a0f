//! Every scene shipped in `scenes/` loads and renders (at a reduced size), and every lighting
//! file there applies to the scene it is written for.

use relight::{render_basis, Lighting, NoProgress, Plan, Scene};
use std::path::Path;

/// `scene` rendered at 24×16, 1 spp; it must not be black.
fn render_small(scene: &Scene, path: &Path) -> relight::BasisSet {
    let mut scene = scene.clone();
    (scene.render.width, scene.render.height, scene.render.spp) = (24, 16, 1);
    let basis = render_basis(&scene, &Plan::new(&scene), &NoProgress).unwrap();
    // A wavelet environment's light is in its transport, not in term images.
    let transport = basis
        .wavelet
        .iter()
        .flat_map(|w| w.entries.iter().flat_map(|e| &e[..3]));
    assert!(
        basis.data.iter().chain(transport).any(|v| *v > 0.0),
        "{} renders black",
        path.display()
    );
    basis
}

#[test]
fn shipped_scenes_render() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            render_small(&Scene::load(&path).unwrap_or_else(|e| panic!("{e}")), &path);
            count += 1;
        }
    }
    assert!(count >= 2, "{count} scenes");
}

/// The glTF gallery (files written by Blender's exporter) loads, renders, and each of its
/// lighting files applies to the scene its name starts with.
#[test]
fn shipped_gltf_scenes_render_and_their_lighting_applies() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/gltf");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "glb") {
            let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(
                scene.notes.iter().all(|n| !n.contains("ignored")),
                "{:?}",
                scene.notes
            );
            let basis = render_small(&scene, &path);
            let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
            for lighting in std::fs::read_dir(dir.join("lighting")).unwrap() {
                let lighting = lighting.unwrap().path();
                if lighting
                    .file_name()
                    .unwrap()
                    .to_str()
                    .unwrap()
                    .starts_with(&format!("{stem}_"))
                {
                    let rig = Lighting::load(&lighting).unwrap().apply(&basis.rig);
                    basis
                        .relight_rig(&rig.unwrap_or_else(|e| panic!("{e}")))
                        .unwrap();
                }
            }
            names.push(stem);
        }
    }
    names.sort();
    assert_eq!(names, ["cornell", "relief", "shelf", "studio"]);
}

#[test]
fn shipped_lighting_applies_to_the_demo_scene() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let scene = Scene::load(&dir.join("demo.toml")).unwrap();
    let builtin = Scene::from_toml(relight::demo::SCENE, "demo", ".").unwrap();
    assert_eq!(
        scene.rig(),
        builtin.rig(),
        "scenes/demo.toml is the built-in demo"
    );
    let rig = Lighting::load(&dir.join("lighting/sunset.toml"))
        .unwrap()
        .apply(&scene.rig())
        .unwrap();
    assert_eq!(rig.lights[2].intensity, 2.5);
}

/// Every lighting file in `scenes/lighting/` names the scene it is for on its first line
/// (`# For scenes/<name>.toml: …`) and applies to that scene's basis, changing its image.
#[test]
fn shipped_lighting_files_apply_to_the_scene_they_name() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut count = 0;
    for entry in std::fs::read_dir(root.join("scenes/lighting")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let first = text.lines().next().unwrap_or_default();
        let scene_path = first
            .strip_prefix("# For ")
            .and_then(|rest| rest.split(':').next())
            .unwrap_or_else(|| panic!("{}: first line names no scene", path.display()));
        let scene = Scene::load(&root.join(scene_path)).unwrap_or_else(|e| panic!("{e}"));
        let basis = render_small(&scene, &path);
        let rig = Lighting::load(&path)
            .unwrap()
            .apply(&basis.rig)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_ne!(
            basis.relight_rig(&rig).unwrap(),
            basis.relight_rig(&basis.rig).unwrap(),
            "{} changes nothing",
            path.display()
        );
        count += 1;
    }
    assert!(count >= 3, "{count} lighting files");
}
