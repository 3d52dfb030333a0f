//! With three lights or more, a shading point's shadow rays are traced together, in packets
//! (`SceneGeometry::unoccluded_packet`); with fewer, one at a time. Each light's term must come
//! out of a many-light render exactly as it does when that light is rendered alone, bit for bit:
//! the packet answers each ray as the single-ray walk does, and the term's sum is formed in the
//! same order.

mod common;
use common::*;
use relight::{BasisSet, Scene};
use std::path::Path;

const W: u32 = 48;
const H: u32 = 32;

/// Point, spot and directional lights placed so that the spheres and meshes shadow each
/// other and the ground for each of them.
fn lights() -> Vec<String> {
    vec![
        point(
            "key",
            [2.0, 3.0, 2.5],
            30.0,
            [1.0, 0.9, 0.8],
            [0.0, 0.0, 1.0],
        ),
        directional("sun", [-1.0, -2.0, -0.7], 1.5, [0.9, 0.95, 1.0]),
        spot(
            "spot",
            [-2.5, 2.5, 1.0],
            [0.8, -1.0, -0.3],
            25.0,
            (20.0, 35.0),
            None,
        ),
        point(
            "low",
            [0.3, 0.2, 2.0],
            4.0,
            [0.6, 0.7, 1.0],
            [0.0, 0.0, 1.0],
        ),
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
fn each_light_of_a_packed_render_is_its_render_alone() {
    let lights = lights();
    let all = basis(&scene_with(&lights));
    assert_eq!(all.layer_names().len(), lights.len());
    for (k, light) in lights.iter().enumerate() {
        let alone = basis(&scene_with(std::slice::from_ref(light)));
        let (packed, single) = (term_bits(&all, k), term_bits(&alone, 0));
        // The comparison has something to compare: lit pixels and pixels in shadow.
        let lit = single.iter().filter(|&&b| f32::from_bits(b) > 0.0).count();
        assert!(lit > single.len() / 10, "light {k}: {lit} lit values");
        assert!(lit < single.len() * 9 / 10, "light {k}: {lit} lit values");
        let differ = packed.iter().zip(&single).filter(|(a, b)| a != b).count();
        assert_eq!(
            differ, 0,
            "light {k}: {differ} values differ from its render alone"
        );
    }
}

#[test]
fn direct_with_packets_matches_the_relit_basis() {
    // `direct` packs the lit terms too; it must still agree with the relit basis within the
    // rounding bound that `tests/linearity.rs` states (the helper checks it pixel by pixel).
    let scene = scene_with(&lights());
    let basis = basis(&scene);
    let checked = assert_relit_equals_direct(&scene, &basis, "");
    assert!(checked > 0);
}
