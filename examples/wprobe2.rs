use relight::environment::{load_map, Cube, MapSplat};
use glam::{Mat3, Vec3};
fn main() {
    let map = load_map(std::path::Path::new("scenes/env/city.exr")).unwrap();
    let total: f64 = (0..map.data.len()).map(|k| map.data[k].x as f64 * map.texel_solid_angle(k / map.width)).sum();
    for n in [8, 16, 32, 64] {
        let cube = Cube::new(n);
        let mut out = vec![Vec3::ZERO; cube.texels()];
        let splat = MapSplat::new(map.width, map.height, cube);
        let mut bands = Vec::new();
        let t0 = std::time::Instant::now();
        for _ in 0..10 { splat.splat_into(&map, Mat3::from_rotation_y(0.3), &mut bands, &mut out); }
        let dt = t0.elapsed().as_secs_f64() / 10.0 * 1e3;
        let p: f64 = (0..cube.texels()).map(|k| out[k].x as f64 * cube.solid_angle(cube.texel(k))).sum();
        println!("N={n} sub {} power ratio {:.8} {dt:.2} ms", splat.sub, p / total);
    }
}
