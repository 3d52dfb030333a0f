//! With three point, spot or directional lights or more, a vertex's lights are shaded first and
//! their shadow rays traced after them (`ShadeContext::estimate_lights`); with fewer, term by
//! term. Each light's term must come out of a batched render exactly as it does from one that
//! is not batched, bit for bit: the same rays, the same values, each term's sum in the same
//! order. An area light (index 0, so that its samples are the same in every scene) joins the
//! batch at the Lambertian surfaces and keeps its MIS at the glossy ones.

mod common;
use common::*;
use relight::{BasisSet, Scene};
use std::path::Path;

const W: u32 = 48;
const H: u32 = 32;

/// A disk light first, then point, spot and directional lights placed so that the spheres and
/// meshes shadow each other and the ground for each of them.
fn lights() -> Vec<String> {
    let inverse_square =
        |name, at, intensity, color| point(name, at, intensity, color, [0., 0., 1.]);
    vec![
        "[[light]]\nname = \"disk\"\ntype = \"disk\"\nposition = [-1.5, 3.0, 0.5]\n\
         direction = [0.3, -1.0, 0.0]\nradius = 0.4\nradiance = 5.0\n\n"
            .to_string(),
        inverse_square("key", [2.0, 3.0, 2.5], 30.0, [1.0, 0.9, 0.8]),
        directional("sun", [-1.0, -2.0, -0.7], 1.5, [0.9, 0.95, 1.0]),
        spot(
            "spot",
            [-2.5, 2.5, 1.0],
            [0.8, -1.0, -0.3],
            25.0,
            (20.0, 35.0),
            None,
        ),
        inverse_square("low", [0.3, 0.2, 2.0], 4.0, [0.6, 0.7, 1.0]),
        directional("grazing", [1.0, -0.25, 0.2], 0.8, [1.0, 0.8, 0.6]),
    ]
}

/// The scene with `lights`: a Lambertian and a glossy sphere, a Gouraud and a Phong-shaded
/// icosphere, on a ground plane.
fn scene_with(lights: &[String]) -> Scene {
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
    let mut text = header(W, H, 4, "sobol", [0.5, 2.2, 6.5], [0.0, 0.0, 0.0])
        + &lambert("matte", [0.7, 0.6, 0.5])
        + &phong("glossy", [0.3, 0.4, 0.6], [0.4, 0.4, 0.4], 40.0)
        + &sphere([-0.2, -0.5, 1.2], 0.5, "matte")
        + &sphere([0.9, -0.6, 0.9], 0.4, "glossy")
        + &mesh("icosphere_left.obj", "gouraud", "matte")
        + &mesh("icosphere_right.obj", "phong", "glossy")
        + &ground(-1.0, "matte");
    for light in lights {
        text += light;
    }
    scene_in(&text, &meshes)
}

fn term_bits(basis: &BasisSet, k: usize) -> Vec<u32> {
    basis.term_image(k).iter().map(|v| v.to_bits()).collect()
}

#[test]
fn each_light_of_a_batched_render_is_its_render_unbatched() {
    let lights = lights();
    let all = basis(&scene_with(&lights));
    assert_eq!(all.layer_names().len(), lights.len());
    let disk = &lights[0];
    for (k, light) in lights.iter().enumerate().skip(1) {
        // The disk and one more light: one that counts towards a batch, so term by term.
        let pair = basis(&scene_with(&[disk.clone(), light.clone()]));
        for (term, in_all) in [(0, 0), (1, k)] {
            let (batched, single) = (term_bits(&all, in_all), term_bits(&pair, term));
            // The comparison has something to compare: lit pixels and pixels in shadow.
            let lit = single.iter().filter(|&&b| f32::from_bits(b) > 0.0).count();
            assert!(lit > single.len() / 10, "light {in_all}: {lit} lit values");
            assert!(
                lit < single.len() * 9 / 10,
                "light {in_all}: {lit} lit values"
            );
            let differ = batched.iter().zip(&single).filter(|(a, b)| a != b).count();
            assert_eq!(
                differ, 0,
                "light {in_all}: {differ} values differ unbatched"
            );
        }
    }
}

/// Without the area light every term is one that every batch takes, and the vertex's terms
/// are the batch's values as they come (`whole_batch` in `render/basis_render.rs`): each is
/// still the light's render alone, bit for bit.
#[test]
fn a_batch_of_lights_alone_is_each_light_unbatched() {
    let lights = &lights()[1..];
    let all = basis(&scene_with(lights));
    assert_eq!(all.layer_names().len(), lights.len());
    for (k, light) in lights.iter().enumerate() {
        let alone = basis(&scene_with(std::slice::from_ref(light)));
        let (batched, single) = (term_bits(&all, k), term_bits(&alone, 0));
        let lit = single.iter().filter(|&&b| f32::from_bits(b) > 0.0).count();
        assert!(lit > single.len() / 10, "light {k}: {lit} lit values");
        let differ = batched.iter().zip(&single).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "light {k}: {differ} values differ unbatched");
    }
}

#[test]
fn direct_with_batches_matches_the_relit_basis() {
    // `direct` batches the lit terms too; it must still agree with the relit basis within the
    // rounding bound that `tests/linearity.rs` states (the helper checks it pixel by pixel).
    let scene = scene_with(&lights());
    let basis = basis(&scene);
    let checked = assert_relit_equals_direct(&scene, &basis, "");
    assert!(checked > 0);
}
