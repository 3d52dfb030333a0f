//! The direction term's footprint against `direct`: for each map of `scenes/env/`, a camera
//! aimed at the map's brightest texel (the sun, or the brightest lamp), 160×120 over 12°, with
//! the sky alone and with a mirror sphere showing the sun; the relit background at 64 spp with
//! footprints (the map averaged over each pixel's square of escaping directions) and without
//! (the map at the mean direction, as before), against `direct` at 2048 spp. Prints, per case,
//! the relative RMSE over the 17×17 pixels around the sun and over the whole image, the worst
//! pixel's relative error there, and the background's relight time both ways (median of 25).
//! Run with `cargo bench --bench background`.

use glam::Vec3;
use relight::environment::{load_map, LatLong};
use relight::{render_basis, render_direct, Image, NoProgress, Plan, Scene};
use std::path::Path;
use std::time::Instant;

const MAPS: [&str; 4] = ["city", "courtyard", "forest", "studio"];

/// The map's brightest texel's direction (by the sum of its channels).
fn brightest(map: &LatLong) -> Vec3 {
    let k = (0..map.data.len())
        .max_by(|&a, &b| {
            map.data[a]
                .element_sum()
                .total_cmp(&map.data[b].element_sum())
        })
        .expect("a non-empty map");
    LatLong::texel_direction(map.width, map.height, k % map.width, k / map.width)
}

fn scene(map: &Path, sun: Vec3, mirror: bool, spp: u32) -> Scene {
    // Looking at the sun, or away from it at a mirror sphere that shows it.
    let (look, shape) = if mirror {
        let c = -sun * 4.0;
        (
            c,
            format!(
                "[[material]]\nname = \"chrome\"\ntype = \"mirror\"\nreflectance = [0.9, 0.9, 0.9]\n\n[[shape]]\ntype = \"sphere\"\ncenter = [{}, {}, {}]\nradius = 1.0\nmaterial = \"chrome\"\n",
                c.x, c.y, c.z
            ),
        )
    } else {
        (sun, String::new())
    };
    let up = if sun.y.abs() > 0.9 {
        "[1.0, 0.0, 0.0]"
    } else {
        "[0.0, 1.0, 0.0]"
    };
    let text = format!(
        "[render]\nwidth = 160\nheight = 120\nspp = {spp}\nsh_order = 1\n\n[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [{}, {}, {}]\nup = {up}\nfov_y = {}\n\n{shape}\n[environment]\nfile = {:?}\n",
        look.x,
        look.y,
        look.z,
        if mirror { 30.0 } else { 12.0 },
        map.display().to_string()
    );
    Scene::from_toml(&text, "background.toml", ".").expect("bench scene")
}

/// Relative RMSE of `a` against `b` over pixels `(x, y)` with `keep(x, y)`, and the worst
/// pixel's relative error (channel sums, over pixels whose reference is not black).
fn errors(a: &Image, b: &Image, keep: impl Fn(usize, usize) -> bool) -> (f64, f64) {
    let (h, w) = (a.data.dim().0, a.data.dim().1);
    let (mut num, mut den, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            if !keep(x, y) {
                continue;
            }
            let (mut sa, mut sb) = (0.0, 0.0);
            for c in 0..3 {
                let (p, q) = (a.data[[y, x, c]] as f64, b.data[[y, x, c]] as f64);
                num += (p - q).powi(2);
                den += q * q;
                (sa, sb) = (sa + p, sb + q);
            }
            if sb > 0.0 {
                worst = worst.max((sa - sb).abs() / sb);
            }
        }
    }
    ((num / den).sqrt(), worst)
}

fn median_ms(mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..25)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[12]
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/env");
    println!("160×120, basis 64 spp, direct 2048 spp; relative RMSE (worst pixel) near the sun | whole image; background relight time\n");
    println!("| map | view | footprints: near the sun | whole | mean direction only: near the sun | whole | time with / without |");
    println!("|---|---|---|---|---|---|---|");
    for name in MAPS {
        let path = dir.join(format!("{name}.exr"));
        let map = load_map(&path).expect("map");
        let sun = brightest(&map);
        for mirror in [false, true] {
            let s = scene(&path, sun, mirror, 64);
            let basis = render_basis(&s, &Plan::new(&s), &NoProgress).expect("basis");
            let mut point = basis.clone();
            point.background.as_mut().expect("background").footprint = None;
            let relit = |b: &relight::BasisSet| {
                let mut image = Image::new(160, 120);
                b.add_background(&b.rig, &mut image).expect("background");
                image
            };
            let (averaged, centre) = (relit(&basis), relit(&point));
            let mut reference_scene = s.clone();
            reference_scene.render.spp = 2048;
            let direct = render_direct(
                &reference_scene,
                &Plan::new(&reference_scene),
                &reference_scene.rig(),
                &NoProgress,
            )
            .expect("direct");
            // The sun's pixel: the brightest of `direct`.
            let (mut sx, mut sy, mut best) = (0, 0, -1.0f32);
            for ((y, x, _), &v) in direct.data.indexed_iter() {
                if v > best {
                    (sx, sy, best) = (x, y, v);
                }
            }
            let near = |x: usize, y: usize| x.abs_diff(sx) <= 8 && y.abs_diff(sy) <= 8;
            let (a_near, a_worst) = errors(&averaged, &direct, near);
            let (a_all, _) = errors(&averaged, &direct, |_, _| true);
            let (c_near, c_worst) = errors(&centre, &direct, near);
            let (c_all, _) = errors(&centre, &direct, |_, _| true);
            let mut image = Image::new(160, 120);
            let t_box = median_ms(|| {
                image.as_mut_slice().fill(0.0);
                basis
                    .add_background(&basis.rig, &mut image)
                    .expect("background");
            });
            let t_point = median_ms(|| {
                image.as_mut_slice().fill(0.0);
                point
                    .add_background(&point.rig, &mut image)
                    .expect("background");
            });
            println!(
                "| {name} | {} | {:.2}% ({:.0}%) | {:.3}% | {:.2}% ({:.0}%) | {:.3}% | {:.2} / {:.2} ms |",
                if mirror { "mirror sphere" } else { "sky" },
                100.0 * a_near,
                100.0 * a_worst,
                100.0 * a_all,
                100.0 * c_near,
                100.0 * c_worst,
                100.0 * c_all,
                t_box,
                t_point
            );
        }
    }
}
