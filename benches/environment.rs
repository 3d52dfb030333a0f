//! The SH order trade under a real high-dynamic-range sky (`scenes/env/city.exr`, sun 35000×
//! the sky): for a shadowed Lambertian scene and a Phong (n = 20) scene, for L = 1..8, the
//! basis render time and the relative RMSE of the relit image against `direct` (the full map,
//! importance-sampled, no SH), over the pixels that see a surface; and the relight time with and
//! without the exact direction term. Prints a table; run with `cargo bench --bench environment`.

mod common;

use common::{relative_rmse, surface_pixels, time};
use relight::{render_basis, render_direct, Image, NoProgress, Plan, Scene};

const REFERENCE_SPP: u32 = 2048;
const BASIS_SPP: u32 = 64;

fn scene(material: &str, order: u32, spp: u32, window: &str) -> Scene {
    let render = format!("width = 160\nheight = 120\nspp = {spp}\nsh_order = {order}");
    common::two_spheres_under_city(&render, material, "", window)
}

const LAMBERT: &str = "[[material]]\nname = \"m\"\ntype = \"lambert\"\nalbedo = [0.8, 0.8, 0.8]";
const PHONG: &str = "[[material]]\nname = \"m\"\ntype = \"phong\"\ndiffuse = [0.5, 0.2, 0.1]\nspecular = [0.3, 0.3, 0.3]\nexponent = 20.0";

fn main() {
    for (name, material) in [
        ("lambert, shadowed", LAMBERT),
        ("phong n=20, shadowed", PHONG),
    ] {
        let reference_scene = scene(material, 0, REFERENCE_SPP, "none");
        let (reference, t_ref) = time(|| {
            render_direct(
                &reference_scene,
                &Plan::new(&reference_scene),
                &reference_scene.rig(),
                &NoProgress,
            )
            .unwrap()
        });
        println!("\n{name}: 160×120, basis {BASIS_SPP} spp; reference: direct, {REFERENCE_SPP} spp, {t_ref:.2} s");
        println!("| L | terms | basis render s | rel. RMSE (no window) | rel. RMSE (hanning) | relight ms | relight + direction term ms |");
        println!("|---|---|---|---|---|---|---|");
        for order in 1..=8 {
            let mut errors = Vec::new();
            let mut row = String::new();
            for window in ["none", "hanning"] {
                let s = scene(material, order, BASIS_SPP, window);
                let plan = Plan::new(&s);
                let (basis, t_render) = time(|| render_basis(&s, &plan, &NoProgress).unwrap());
                let surface = surface_pixels(&basis);
                let mut image = Image::new(basis.meta.width, basis.meta.height);
                basis.relight_rig_into(&basis.rig, &mut image).unwrap();
                errors.push(relative_rmse(&image, &reference, &surface));
                if window == "none" {
                    let weights = basis.default_weights();
                    let runs = 200;
                    let (_, t_plain) = time(|| {
                        (0..runs).for_each(|_| basis.relight_into(&weights, &mut image).unwrap())
                    });
                    let (_, t_full) = time(|| {
                        (0..runs)
                            .for_each(|_| basis.relight_rig_into(&basis.rig, &mut image).unwrap())
                    });
                    row = format!(
                        "| {order} | {} | {t_render:.2} | {{}} | {{}} | {:.3} | {:.3} |",
                        basis.terms.len(),
                        t_plain / runs as f64 * 1e3,
                        t_full / runs as f64 * 1e3
                    );
                }
            }
            println!(
                "{}",
                row.replacen("{}", &format!("{:.4}", errors[0]), 1)
                    .replacen("{}", &format!("{:.4}", errors[1]), 1)
            );
        }
    }
}
