use relight::environment::load_map;
fn main() {
    for m in ["city", "courtyard", "forest", "studio"] {
        let map = load_map(std::path::Path::new(&format!("scenes/env/{m}.exr"))).unwrap();
        println!("{m}: {:.3} {:.3} {:.3}", map.power_share(0.001), map.power_share(0.01), map.power_share(0.0001));
    }
    let sky = relight::environment::Sky::default().to_map(1024, 512);
    println!("sky: {:.3}", sky.power_share(0.001));
}
