//! The basis file: an EXR with one named layer per term, in either layout, that reads back
//! bit-exactly with the scene's defaults; files of the release before still load.

mod common;
use common::*;
use relight::{BasisSet, Precision};

fn small_text() -> String {
    two_spheres(21, 11, 2) + &ambient([0.05, 0.06, 0.07])
}

fn small_basis() -> BasisSet {
    basis(&scene(&small_text()))
}

#[test]
fn f32_basis_reads_back_bit_exactly_with_its_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.exr");
    let basis = small_basis();
    basis.save(&path, Precision::F32).unwrap();
    let back = BasisSet::load(&path).unwrap();
    assert_eq!(back.layer_names(), ["light.key", "light.sun", "ambient"]);
    assert_eq!(back.meta, basis.meta);
    assert_eq!(back.rig, basis.rig);
    assert_eq!(back.default_weights(), basis.default_weights());
    let bits = |b: &BasisSet| b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back), bits(&basis));
}

/// A basis records the view rays it was rendered with (`relight.view_rays`); files from
/// before the attribute read as 1, the camera ray looking itself.
#[test]
fn the_view_rays_of_a_render_survive_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.exr");
    let text = small_text()
        + "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.5, 2.0, -0.5]\nu = [1.0, 0.0, 0.0]\nv = [0.0, 0.0, 1.0]\nradiance = 3.0\n\n";
    let basis = basis(&scene(&text));
    assert_eq!(basis.meta.view_rays, 4, "auto, with an area light");
    basis.save(&path, Precision::F32).unwrap();
    assert_eq!(BasisSet::load(&path).unwrap().meta, basis.meta);
    assert_eq!(small_basis().meta.view_rays, 1);
    for old in [
        "basis_v1_multipart.exr",
        "basis_v2_multipart_rank2.exr",
        "basis_v3_single.exr",
    ] {
        assert_eq!(
            BasisSet::load(&data(old)).unwrap().meta.view_rays,
            1,
            "{old}"
        );
    }
}

#[test]
fn f16_basis_rounds_once_and_reads_back_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let basis = small_basis();
    basis
        .save(&dir.path().join("h.exr"), Precision::F16)
        .unwrap();
    let back = BasisSet::load(&dir.path().join("h.exr")).unwrap();
    for (a, b) in basis.data.iter().zip(back.data.iter()) {
        assert_eq!(
            *b,
            half::f16::from_f32(*a).to_f32(),
            "f16 storage is one round-to-nearest"
        );
    }
    // Values already representable in f16 survive a second round trip unchanged.
    back.save(&dir.path().join("h2.exr"), Precision::F16)
        .unwrap();
    assert_eq!(
        BasisSet::load(&dir.path().join("h2.exr")).unwrap().data,
        back.data
    );
}

#[test]
fn f16_overflow_is_an_error_not_infinity() {
    let dir = tempfile::tempdir().unwrap();
    let mut basis = small_basis();
    basis.data[[0, 3, 4, 1]] = 1e5; // above f16's 65504
    let path = dir.path().join("o.exr");
    let err = basis.save(&path, Precision::F16).unwrap_err().to_string();
    assert!(
        err.contains("overflows f16") && err.contains("o.exr"),
        "{err}"
    );
    assert!(!path.exists());
    basis.save(&path, Precision::F32).unwrap();
}

#[test]
fn a_disabled_default_survives_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut basis = small_basis();
    basis.rig.lights[1].enabled = false;
    basis
        .save(&dir.path().join("d.exr"), Precision::F32)
        .unwrap();
    let back = BasisSet::load(&dir.path().join("d.exr")).unwrap();
    assert_eq!(back.default_weights()[1], [0.0; 3]);
    assert_eq!(back.rig, basis.rig);
}

// ---- Layouts: one part with `<layer>.R/G/B` channels by default, one part per layer on request.

use relight::basis::{Layout, Rank};
use std::path::{Path, PathBuf};

/// The terms of `tests/data/old_basis.toml`, in weight order.
const FIXTURE_TERMS: [&str; 8] = [
    "light.key",
    "light.fill",
    "light.sun",
    "ambient",
    "sh.0.0",
    "sh.1.-1",
    "sh.1.0",
    "sh.1.1",
];

/// The basis files and relit images written by the release before the single-part layout.
fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")).join(name)
}

/// The fixtures' scene (the demo, small, under the courtyard map), rendered now.
fn map_basis() -> BasisSet {
    let path = data("old_basis.toml");
    basis(&relight::Scene::load(&path).unwrap())
}

/// (part name, its size, its channel names) of every part of an EXR file, as the exr crate
/// reads it without relight's own reader.
fn parts(path: &Path) -> Vec<(String, (usize, usize), Vec<String>)> {
    let image = exr::prelude::read_all_data_from_file(path).unwrap();
    image
        .layer_data
        .iter()
        .map(|l| {
            (
                l.attributes
                    .layer_name
                    .as_ref()
                    .map(|n| n.to_string())
                    .unwrap_or_default(),
                (l.size.width(), l.size.height()),
                l.channel_data
                    .list
                    .iter()
                    .map(|c| c.name.to_string())
                    .collect(),
            )
        })
        .collect()
}

fn bits(b: &BasisSet) -> Vec<u32> {
    b.data.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn default_layout_is_one_part_whose_channels_are_prefixed_by_the_layer() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.exr");
    small_basis().save(&path, Precision::F32).unwrap();
    let parts = parts(&path);
    assert_eq!(parts.len(), 1, "{parts:?}");
    let (_, size, channels) = &parts[0];
    assert_eq!(*size, (21, 11));
    let mut expected: Vec<String> = ["light.key", "light.sun", "ambient"]
        .iter()
        .flat_map(|l| ["R", "G", "B"].map(|c| format!("{l}.{c}")))
        .collect();
    expected.sort();
    assert_eq!(*channels, expected);
}

#[test]
fn an_environment_map_goes_to_a_second_part_of_its_own_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.exr");
    let basis = map_basis();
    basis.save(&path, Precision::F32).unwrap();
    let parts = parts(&path);
    assert_eq!(parts.len(), 2, "{parts:?}");
    let channels = &parts[0].2;
    for layer in [
        "light.key",
        "ambient",
        "sh.1.-1",
        "env.direction",
        "env.throughput",
        "env.footprint",
    ] {
        for c in ["R", "G", "B"] {
            let name = format!("{layer}.{c}");
            assert!(channels.contains(&name), "{name} not in {channels:?}");
        }
    }
    assert!(channels.iter().all(|c| c.contains('.')), "{channels:?}");
    assert_eq!(parts[1].0, "env.map");
    assert_eq!(parts[1].1, (256, 128), "the courtyard_256 map's own size");
    assert_eq!(parts[1].2, ["B", "G", "R"]);
}

#[test]
fn both_layouts_read_back_bit_exactly_compressed_or_not() {
    let dir = tempfile::tempdir().unwrap();
    let full = map_basis();
    let low = full.compress(Rank::Fixed(3)).unwrap();
    for (what, basis) in [("full", &full), ("rank 3", &low)] {
        for layout in [Layout::Single, Layout::Multipart] {
            for precision in [Precision::F32, Precision::F16] {
                let path = dir.path().join("b.exr");
                basis.save_as(&path, precision, layout).unwrap();
                let back = BasisSet::load(&path).unwrap();
                let case = format!("{what}, {layout:?}, {precision:?}");
                assert_eq!(back.terms, basis.terms, "{case}");
                assert_eq!(back.rig, basis.rig, "{case}");
                assert_eq!(back.meta, basis.meta, "{case}");
                assert_eq!(back.mixing, basis.mixing, "{case}");
                assert_eq!(back.background.is_some(), basis.background.is_some());
                match precision {
                    Precision::F32 => assert_eq!(bits(&back), bits(basis), "{case}"),
                    // f16 rounds once: saving what was read gives the same bits again.
                    Precision::F16 => {
                        back.save_as(&path, precision, layout).unwrap();
                        let again = BasisSet::load(&path).unwrap();
                        assert_eq!(bits(&again), bits(&back), "{case}");
                    }
                }
            }
        }
    }
}

#[test]
fn multipart_layout_keeps_one_part_per_layer() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.exr");
    map_basis()
        .save_as(&path, Precision::F32, Layout::Multipart)
        .unwrap();
    let parts = parts(&path);
    let names: Vec<&str> = parts.iter().map(|p| p.0.as_str()).collect();
    let expected: Vec<&str> = FIXTURE_TERMS
        .iter()
        .copied()
        .chain([
            "env.direction",
            "env.throughput",
            "env.footprint",
            "env.map",
        ])
        .collect();
    assert_eq!(names, expected);
    assert!(parts.iter().all(|p| p.2 == ["B", "G", "R"]), "{parts:?}");
}

#[test]
fn bases_written_by_the_release_before_still_load_and_relight_as_they_did() {
    // `tests/data/*_default.exr` are `relight apply` of each basis by that release: the same
    // file must give the same image, bit for bit (same terms, weights and kernel order).
    for (basis, image, compressed) in [
        (
            "basis_v1_multipart.exr",
            "basis_v1_multipart_default.exr",
            false,
        ),
        (
            "basis_v2_multipart_rank2.exr",
            "basis_v2_multipart_rank2_default.exr",
            true,
        ),
    ] {
        let basis = BasisSet::load(&data(basis)).unwrap();
        assert_eq!(basis.mixing.is_some(), compressed);
        assert_eq!(basis.layer_names(), FIXTURE_TERMS);
        let relit = basis.relight_rig(&basis.rig).unwrap();
        let before = relight::io::read_exr_rgb(&data(image)).unwrap();
        let bits =
            |i: &relight::Image| i.as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&relit), bits(&before), "{image}");
    }
}

/// The reader copies each layer once, into the basis (or, for the direction term's layers,
/// into arrays of their own), and checks it there: a non-finite value is a one-line error
/// naming the layer, never a basis with that value in it.
#[test]
fn a_layer_with_a_non_finite_value_is_refused_by_name() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.exr");
    small_basis().save(&good, Precision::F32).unwrap();
    let with_map = dir.path().join("map.exr");
    map_basis().save(&with_map, Precision::F32).unwrap();
    let (width, height) = (21usize, 11usize);
    // The file `from` with channel `channel` of part 0 changed by `change`, written by exr's
    // own writer.
    let changed_in = |from: &Path, channel: &str, change: &dyn Fn(&mut Vec<f32>)| {
        let mut image = read_all_flat_layers_from_file(from).unwrap();
        let samples = image.layer_data[0]
            .channel_data
            .list
            .iter_mut()
            .find(|c| c.name.to_string() == channel)
            .map(|c| &mut c.sample_data)
            .unwrap();
        let FlatSamples::F32(values) = samples else {
            panic!("{channel} is f32")
        };
        change(values);
        let path = dir.path().join(format!("{channel}.exr"));
        image.write().to_file(&path).unwrap();
        BasisSet::load(&path).map(|_| ()).unwrap_err().to_string()
    };
    let changed =
        |channel: &str, change: &dyn Fn(&mut Vec<f32>)| changed_in(&good, channel, change);
    let err = changed("light.sun.G", &|v| v[width * height - 1] = f32::NAN);
    assert!(
        err.contains("layer 'light.sun': holds a non-finite value (NaN)"),
        "{err}"
    );
    let err = changed("ambient.B", &|v| v[3] = f32::NEG_INFINITY);
    assert!(
        err.contains("layer 'ambient': holds a non-finite value (-inf)"),
        "{err}"
    );
    let err = changed_in(&with_map, "env.throughput.R", &|v| v[0] = f32::INFINITY);
    assert!(
        err.contains("layer 'env.throughput': holds a non-finite value (inf)"),
        "{err}"
    );
    // The unchanged files load: the errors come from the changes.
    assert!(BasisSet::load(&good).is_ok());
    assert!(BasisSet::load(&with_map).is_ok());
}

/// The reader decodes the blocks itself, straight into the basis: a file that another writer
/// laid out differently (tiles, other codecs, lines bottom up) reads back the same, bit for
/// bit, as the file relight wrote; the direction term and the map too.
#[test]
fn a_basis_laid_out_by_another_writer_reads_back_bit_exactly() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let original = dir.path().join("original.exr");
    map_basis().save(&original, Precision::F32).unwrap();
    let expected = BasisSet::load(&original).unwrap();
    let encodings = [
        (
            Compression::RLE,
            Blocks::Tiles(Vec2(8, 8)),
            LineOrder::Increasing,
        ),
        (Compression::PIZ, Blocks::ScanLines, LineOrder::Decreasing),
        (
            Compression::ZIP1,
            Blocks::Tiles(Vec2(16, 4)),
            LineOrder::Decreasing,
        ),
        (
            Compression::Uncompressed,
            Blocks::ScanLines,
            LineOrder::Increasing,
        ),
    ];
    for (compression, blocks, line_order) in encodings {
        let mut image = read_all_flat_layers_from_file(&original).unwrap();
        for layer in &mut image.layer_data {
            layer.encoding = Encoding {
                compression,
                blocks,
                line_order,
            };
        }
        let path = dir.path().join("again.exr");
        image.write().to_file(&path).unwrap();
        let what = format!("{compression:?}, {blocks:?}, {line_order:?}");
        let back = BasisSet::load(&path).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(bits(&back), bits(&expected), "{what}");
        assert_eq!(back.rig, expected.rig, "{what}");
        let background = |b: &BasisSet| {
            let g = b
                .background
                .as_ref()
                .expect("the map basis has a direction term");
            let footprint = g.footprint.as_ref().expect("and its footprint");
            [&g.directions, &g.throughput, footprint]
                .map(|a| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        };
        assert_eq!(background(&back), background(&expected), "{what}");
    }
}

/// Every block of a part must come once: a block whose line is changed to another's is there
/// twice and the other not at all, which is refused by part and position, not read as zeros.
#[test]
fn a_block_that_comes_twice_is_refused_by_its_position() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.exr");
    // 21 × 40 pixels: three blocks of 16 lines in one part (ZIP, the default layout).
    let basis = basis(&scene(
        &(two_spheres(21, 40, 2) + &ambient([0.05, 0.06, 0.07])),
    ));
    basis.save(&path, Precision::F32).unwrap();
    let bytes = second_block_made_first(&std::fs::read(&path).unwrap(), 3);
    let bad = dir.path().join("twice.exr");
    std::fs::write(&bad, &bytes).unwrap();
    let err = BasisSet::load(&bad).map(|_| ()).unwrap_err().to_string();
    assert!(
        err.contains("twice.exr") && err.contains("part 0: the block at (0, 0) appears twice"),
        "{err}"
    );
    assert!(BasisSet::load(&path).is_ok(), "the file unchanged loads");
}
