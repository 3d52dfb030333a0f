//! The sweep API and the fast kernel: sweep frames equal one-off applies, the kernel equals the
//! straightforward sum within its bound for f32 and f16 on random sizes, weights and K.

mod common;
use common::*;
use proptest::prelude::*;
use relight::basis::relight_into;
use relight::lighting::{Sweep, SweepParameter, Weight};
use relight::scene::SweepFile;
use relight::{BasisSet, Precision};
use relight::{Lighting, Relighter};

/// The lighting-file text of one frame, from its value and colour.
type LightingText = Box<dyn Fn(f32, glam::Vec3) -> String>;

fn small_basis(with_environment: bool) -> BasisSet {
    let mut text = two_spheres(19, 13, 2);
    if with_environment {
        text = text.replace("spp =", "sh_order = 3\nspp =") + "[environment]\ntype = \"sky\"\nsun_radius = 8.0\nsun_radiance = [30.0, 28.0, 25.0]\n";
    }
    basis(&scene(&text))
}

#[test]
fn a_sweep_frame_equals_a_one_off_apply() {
    let basis = small_basis(true);
    let relighter = Relighter::new(&basis, Precision::F32).unwrap();
    let fade = SweepFile::from_toml(
        "frames = 5\nparameter = \"light.key.intensity\"\nfrom = 0.0\nto = 40.0\n",
        "fade.toml",
    )
    .unwrap()
    .sweep;
    let turn = SweepFile::from_toml(
        "frames = 8\nparameter = \"environment.rotation\"\nfrom = 0.0\nto = 360.0\naxis = [0.0, 1.0, 0.0]\nendpoint = false\n",
        "turn.toml",
    )
    .unwrap()
    .sweep;
    let colour = Sweep {
        parameter: SweepParameter::LightColor {
            light: "sun".into(),
        },
        from: glam::Vec3::ONE,
        to: glam::Vec3::new(1.0, 0.4, 0.1),
        frames: 3,
        endpoint: true,
    };
    let warm = SweepFile::from_toml(
        "frames = 3\nparameter = \"light.key.temperature\"\nfrom = 2000.0\nto = 9000.0\n",
        "warm.toml",
    )
    .unwrap()
    .sweep;
    let stops = SweepFile::from_toml(
        "frames = 6\nparameter = \"light.sun.exposure\"\nfrom = -2.0\nto = 3.0\n",
        "stops.toml",
    )
    .unwrap()
    .sweep;
    let cases: [(&Sweep, LightingText); 5] = [
        (
            &fade,
            Box::new(|x, _| format!("[light.key]\nintensity = {x:?}\n")),
        ),
        (
            &turn,
            Box::new(|x, _| {
                format!("[environment]\nrotation = {{ axis = [0.0, 1.0, 0.0], degrees = {x:?} }}\n")
            }),
        ),
        (
            &colour,
            Box::new(|_, c| format!("[light.sun]\ncolor = {}\n", v(c.to_array()))),
        ),
        (
            &warm,
            Box::new(|x, _| format!("[light.key]\ntemperature = {x:?}\n")),
        ),
        (
            &stops,
            Box::new(|x, _| format!("[light.sun]\nexposure = {x:?}\n")),
        ),
    ];
    for (sweep, lighting) in cases {
        let mut frames = Vec::new();
        relighter
            .sweep(&basis.rig, sweep, |_, image| {
                frames.push(image.clone());
                Ok(())
            })
            .unwrap();
        assert_eq!(frames.len(), sweep.frames);
        for (i, frame) in frames.iter().enumerate() {
            let value = sweep.from + (sweep.to - sweep.from) * sweep.t(i);
            let rig = Lighting::from_toml(&lighting(value.x, value), "one-off.toml")
                .unwrap()
                .apply(&basis.rig)
                .unwrap();
            // Same rig, same kernel: bit-identical.
            assert_eq!(
                frame,
                &basis.relight_rig(&rig).unwrap(),
                "{:?} frame {i}",
                sweep.parameter
            );
        }
    }
    assert_eq!(
        turn.t(7),
        7.0 / 8.0,
        "a full turn without repeating frame 0"
    );
}

#[test]
fn f16_relighting_errs_by_the_f16_rounding_only() {
    let basis = small_basis(false);
    let weights = basis.default_weights();
    let (full, half) = (
        Relighter::new(&basis, Precision::F32).unwrap(),
        Relighter::new(&basis, Precision::F16).unwrap(),
    );
    let mut a = relight::Image::new(basis.meta.width, basis.meta.height);
    let mut b = a.clone();
    full.relight_into(&weights, &mut a).unwrap();
    half.relight_into(&weights, &mut b).unwrap();
    let n = a.as_slice().len();
    let data = basis.data.as_slice().unwrap();
    let (mut worst, mut sum_sq, mut ref_sq) = (0f64, 0f64, 0f64);
    for i in 0..n {
        let scale: f64 = (0..weights.len())
            .map(|k| (weights[k][i % 3] as f64 * data[k * n + i] as f64).abs())
            .sum();
        let err = (a.as_slice()[i] - b.as_slice()[i]).abs() as f64;
        // Each stored value rounds by ≤ 2⁻¹¹ relative (round to nearest, 11 significant bits);
        // both sums add ≤ γ_K each.
        let bound = (2f64.powi(-11) + 2.0 * (weights.len() as f64 + 1.0) * U) * scale;
        assert!(
            err <= bound,
            "float {i}: {} vs {}",
            a.as_slice()[i],
            b.as_slice()[i]
        );
        worst = worst.max(err / scale.max(1e-30));
        sum_sq += err * err;
        ref_sq += (a.as_slice()[i] as f64).powi(2);
    }
    println!(
        "f16 basis: relative RMSE {:.2e}, worst relative error {worst:.2e}",
        (sum_sq / ref_sq).sqrt()
    );
    // An f16 basis whose value overflows 65504 is refused, never Inf.
    let mut bright = basis.clone();
    bright.data[[0, 0, 0, 0]] = 1e5;
    assert!(Relighter::new(&bright, Precision::F16).is_err());
}

#[test]
fn sweep_file_errors_name_the_key() {
    for (text, key) in [
        ("frames = 0\nparameter = \"environment.scale\"\nfrom = 0.0\nto = 1.0\n", "frames"),
        ("frames = 3\nparameter = \"light.key.size\"\nfrom = 0.0\nto = 1.0\n", "parameter"),
        ("frames = 3\nparameter = \"environment.rotation\"\nfrom = 0.0\nto = 1.0\n", "axis"),
        ("frames = 3\nparameter = \"light.key.color\"\nfrom = 0.0\nto = 1.0\n", "from"),
        ("frames = 3\nparameter = \"environment.scale\"\nfrom = 0.0\nto = 1.0\nformat = \"gif\"\n", "format"),
    ] {
        let err = SweepFile::from_toml(text, "s.toml").unwrap_err().to_string();
        assert!(err.starts_with("s.toml:") && err.contains(&format!("`{key}`")), "{err}");
    }
    let basis = small_basis(false);
    let sweep = SweepFile::from_toml(
        "frames = 2\nparameter = \"light.fill.intensity\"\nfrom = 0.0\nto = 1.0\n",
        "s.toml",
    )
    .unwrap()
    .sweep;
    let err = sweep.rig(&basis.rig, 0).unwrap_err().to_string();
    assert!(err.contains("fill") && err.contains("key, sun"), "{err}");
}

fn kernel_case() -> impl Strategy<Value = (usize, Vec<Weight>, Vec<f32>)> {
    // Pixel counts around the 16384-pixel chunk and the 8-pixel vector step, K from 0 to 9.
    (
        prop_oneof![1usize..40, 4090usize..4110, 16380usize..16400],
        0usize..10,
    )
        .prop_flat_map(|(pixels, k)| {
            let weights = prop::collection::vec(
                prop_oneof![
                    Just([0.0f32; 3]),
                    [-4.0f32..4.0, -4.0f32..4.0, -4.0f32..4.0]
                ],
                k,
            );
            let basis = prop::collection::vec(-2.0f32..8.0, pixels * 3 * k);
            (Just(pixels), weights, basis)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The blocked kernel equals the exact sum within γ_K · Σ|w B| (u = 2⁻²⁴; the stored f16
    /// values are the reference for the f16 path), on random sizes, K and weights.
    #[test]
    fn kernel_matches_the_exact_sum((pixels, weights, basis) in kernel_case()) {
        let n = pixels * 3;
        let k = weights.len();
        let halves: Vec<half::f16> = basis.iter().map(|v| half::f16::from_f32(*v)).collect();
        let widened: Vec<f32> = halves.iter().map(|v| v.to_f32()).collect();
        let (mut a, mut b) = (vec![f32::NAN; n], vec![f32::NAN; n]);
        relight_into(&basis, &weights, &mut a);
        relight_into(&halves, &weights, &mut b);
        let gamma = k as f64 * U / (1.0 - k as f64 * U);
        for (values, out) in [(&basis, &a), (&widened, &b)] {
            for i in 0..n {
                let exact: f64 = (0..k).map(|t| weights[t][i % 3] as f64 * values[t * n + i] as f64).sum();
                let scale: f64 = (0..k).map(|t| (weights[t][i % 3] as f64 * values[t * n + i] as f64).abs()).sum();
                prop_assert!((out[i] as f64 - exact).abs() <= gamma * scale, "float {} of {}: {} vs {}", i, n, out[i], exact);
            }
        }
    }
}

#[test]
fn write_frames_writes_every_frame_and_a_failure_says_how_many_it_wrote() {
    use relight::relight::{frame_path, write_frames};
    let basis = small_basis(false);
    let file = SweepFile::from_toml(
        "frames = 4\nparameter = \"light.key.intensity\"\nfrom = 0.0\nto = 30.0\nformat = \"exr\"\n",
        "fade.toml",
    )
    .unwrap();
    let relighter = Relighter::new(&basis, Precision::F32).unwrap();
    let dir = tempfile::tempdir().unwrap();
    // The frames are written on a thread of their own: the progress counts each one written.
    struct Count(std::sync::atomic::AtomicU64);
    impl relight::render::Progress for Count {
        fn start(&self, total: u64) {
            assert_eq!(total, 4);
        }
        fn advance(&self, n: u64) {
            self.0.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
        }
    }
    let count = Count(std::sync::atomic::AtomicU64::new(0));
    let written = write_frames(&relighter, &basis.rig, &file, dir.path(), &count).unwrap();
    assert_eq!(count.0.into_inner(), 4);
    assert_eq!(written.files.len(), 4);
    for (i, path) in written.files.iter().enumerate() {
        assert_eq!(*path, frame_path(dir.path(), &file, i));
        let rig = file.sweep.rig(&basis.rig, i).unwrap();
        let read = relight::io::read_exr_rgb(path).unwrap();
        assert_eq!(read, basis.relight_rig(&rig).unwrap(), "frame {i}");
    }
    // Frame 2 cannot be written (a folder stands in its place): frames 0 and 1 are there, and
    // the error says so.
    let blocked = tempfile::tempdir().unwrap();
    std::fs::create_dir(frame_path(blocked.path(), &file, 2)).unwrap();
    let err = write_frames(
        &relighter,
        &basis.rig,
        &file,
        blocked.path(),
        &relight::NoProgress,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("stopped after writing 2 of 4 frames"), "{err}");
    assert!(frame_path(blocked.path(), &file, 1).exists());
    assert!(!frame_path(blocked.path(), &file, 3).exists());
}
