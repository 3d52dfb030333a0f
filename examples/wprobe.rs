use glam::Vec3;
use relight::environment::{save_map, LatLong};
use relight::{render_basis, render_direct, NoProgress, Plan, Scene};
fn main() {
    let dir = std::env::temp_dir().join("wprobe");
    std::fs::create_dir_all(&dir).unwrap();
    let map = LatLong::from_fn(256, 128, |d| if d.y > 0.0 { Vec3::new(1.0, 0.5, 0.25) * (1.0 + d.x) } else { Vec3::splat(0.2) });
    save_map(&map, &dir.join("m.exr")).unwrap();
    for basis in ["sh", "wavelet"] {
        let text = format!("[render]\nwidth = 32\nheight = 24\nspp = 16\nsh_order = 8\n[camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\n[[material]]\nname = \"m\"\ntype = \"lambert\"\nalbedo = [1.0, 1.0, 1.0]\n[[shape]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n[environment]\nfile = \"m.exr\"\nbasis = \"{basis}\"\ncube_size = 8\n");
        let scene = Scene::from_toml(&text, "p.toml", &dir).unwrap();
        let plan = Plan::new(&scene);
        let b = render_basis(&scene, &plan, &NoProgress).unwrap();
        let img = b.relight_rig(&b.rig).unwrap();
        let mut s2 = scene.clone(); s2.render.spp = 2048; let d = render_direct(&s2, &Plan::new(&s2), &s2.rig(), &NoProgress).unwrap();
        for (x, y) in [(16, 12), (13, 10), (19, 14), (16, 8)] {
            println!("{basis} ({x},{y}) relit {:?} direct {:?}", img.pixel(x, y), d.pixel(x, y));
        }
    }
}
