//! Every scene shipped in `scenes/` loads and renders (at a reduced size), and every lighting
//! file there applies to the scene it is written for.

use relight::{render_basis, Lighting, NoProgress, Plan, Scene};
use std::path::Path;

#[test]
fn shipped_scenes_render() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            (scene.render.width, scene.render.height, scene.render.spp) = (24, 16, 1);
            let basis = render_basis(&scene, &Plan::new(&scene), &NoProgress).unwrap();
            assert!(
                basis.data.iter().any(|v| *v > 0.0),
                "{} renders black",
                path.display()
            );
            count += 1;
        }
    }
    assert!(count >= 2, "{count} scenes");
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
