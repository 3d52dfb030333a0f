//! One clear, one-line error per problem: NaN, negative radiance, 3:2, truncated, garbage,
//! missing, wrong extension, a compression the decoder cannot read; atomic, checked saving.

use super::*;
use relight::environment::save_map;

/// A small valid map file, for the corrupting tests.
fn valid_file(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("valid.exr");
    save_map(&LatLong::constant(16, 8, Vec3::splat(0.25)), &path).unwrap();
    path
}

#[test]
fn unsupported_compression_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = std::fs::read(valid_file(dir.path())).unwrap();
    let key = b"compression\0compression\0";
    let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
    assert_eq!(bytes[at], 3, "save_map writes ZIP (code 3)");
    for (code, name) in [
        (11u8, "HTJ2K32"),
        (10, "HTJ2K256"),
        (42, "unknown compression code 42"),
    ] {
        bytes[at] = code; // 8 lines fit one block of every compression: the layout stays valid
        let path = dir.path().join(format!("code{code}.exr"));
        std::fs::write(&path, &bytes).unwrap();
        let message = load_error(&path);
        assert!(
            message.contains(name) && message.contains("cannot decode"),
            "{message}"
        );
    }
}

#[test]
fn bad_files_give_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let nan = dir.path().join("nan.exr");
    write_exr(&nan, 16, 8, |i, j| {
        if (i, j) == (3, 5) {
            [0.0, f32::NAN, 0.0]
        } else {
            [1.0; 3]
        }
    });
    let message = load_error(&nan);
    assert!(
        message.contains("non-finite") && message.contains("i = 3, j = 5"),
        "{message}"
    );

    let negative = dir.path().join("negative.exr");
    write_exr(&negative, 16, 8, |i, j| {
        if (i, j) == (7, 2) {
            [-0.5, 1.0, 1.0]
        } else {
            [1.0; 3]
        }
    });
    let message = load_error(&negative);
    assert!(
        message.contains("negative") && message.contains("i = 7, j = 2"),
        "{message}"
    );

    // Noise within 1 % of the mean is set to 0, not an error (real maps carry it).
    let noise = dir.path().join("noise.exr");
    write_exr(&noise, 16, 8, |i, _| {
        if i == 1 {
            [-0.005, 1.0, 1.0]
        } else {
            [1.0; 3]
        }
    });
    assert_eq!(load_map(&noise).unwrap().data[1], Vec3::new(0.0, 1.0, 1.0));

    let wide = dir.path().join("three_by_two.exr");
    write_exr(&wide, 48, 32, |_, _| [1.0; 3]);
    let message = load_error(&wide);
    assert!(
        message.contains("2:1") && message.contains("48×32") && message.contains("3:2"),
        "{message}"
    );

    let valid = std::fs::read(valid_file(dir.path())).unwrap();
    let truncated = dir.path().join("truncated.exr");
    std::fs::write(&truncated, &valid[..valid.len() - 20]).unwrap();
    let message = load_error(&truncated);
    assert!(message.contains("truncated"), "{message}");
    let header_only = dir.path().join("header_only.exr");
    std::fs::write(&header_only, &valid[..valid.len() / 3]).unwrap();
    let message = load_error(&header_only);
    assert!(message.contains("truncated"), "{message}");

    let garbage = dir.path().join("garbage.exr");
    std::fs::write(&garbage, b"this is not an image at all, just text\n").unwrap();
    let message = load_error(&garbage);
    assert!(message.contains("not an OpenEXR file"), "{message}");
    let garbage_hdr = dir.path().join("garbage.hdr");
    std::fs::write(&garbage_hdr, b"this is not an image at all, just text\n").unwrap();
    let message = load_error(&garbage_hdr);
    assert!(message.contains("not a Radiance HDR file"), "{message}");

    let missing = dir.path().join("missing.exr");
    let message = load_error(&missing);
    assert!(
        message.contains("cannot read") && message.contains("No such file"),
        "{message}"
    );

    let png = dir.path().join("map.png");
    std::fs::write(&png, &valid).unwrap();
    let message = load_error(&png);
    assert!(
        message.contains(".exr") && message.contains(".hdr"),
        "{message}"
    );
}

#[test]
fn save_map_is_atomic_and_refuses_non_finite() {
    let dir = tempfile::tempdir().unwrap();
    let mut map = LatLong::constant(8, 4, Vec3::ONE);
    map.data[9] = Vec3::new(f32::INFINITY, 0.0, 0.0);
    let path = dir.path().join("inf.exr");
    let message = save_map(&map, &path).unwrap_err().to_string();
    assert!(
        message.contains("non-finite") && message.contains("(1, 1)"),
        "{message}"
    );
    let nowhere = dir.path().join("no/such/folder/map.exr");
    assert!(save_map(&LatLong::constant(8, 4, Vec3::ONE), &nowhere).is_err());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing left behind"
    );
}

/// `exr` places each block where the block says: a map file in which one block's first line
/// is written over another's has a block twice and one never, and its texels are refused by
/// position, not read as black.
#[test]
fn a_block_that_comes_twice_leaves_no_black_rows() {
    let dir = tempfile::tempdir().unwrap();
    // 40 rows: three blocks of 16 lines (ZIP).
    let path = dir.path().join("tall.exr");
    save_map(&LatLong::constant(80, 40, Vec3::splat(0.25)), &path).unwrap();
    let bytes = crate::common::second_block_made_first(&std::fs::read(&path).unwrap(), 3);
    let bad = dir.path().join("twice.exr");
    std::fs::write(&bad, &bytes).unwrap();
    let message = load_error(&bad);
    assert!(
        message.contains("twice.exr")
            && message.contains("corrupt OpenEXR (ZIP compression): texel (0, 16) is in no block"),
        "{message}"
    );
    assert!(
        relight::environment::load_map(&path).is_ok(),
        "the file unchanged loads"
    );
}
