//! The basis file: a multi-layer EXR that reads back bit-exactly, with the scene's defaults.

mod common;
use common::*;
use relight::{BasisSet, Precision};

fn small_basis() -> BasisSet {
    let text = two_spheres(21, 11, 2) + &ambient([0.05, 0.06, 0.07]);
    basis(&scene(&text))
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
