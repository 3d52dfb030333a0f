//! A render's fingerprint: a 64-bit FNV-1a hash of everything its pixels depend on (the
//! scene's render settings, camera, materials, shapes, lights, ambient and environment, the
//! plan's terms, and this build's version), not of where the scene file lies. Shards and
//! checkpoints carry it, so that `merge` and `render --resume` refuse pieces of other renders.

use super::Plan;
use crate::scene::Scene;
use std::fmt::Write;

/// FNV-1a over the bytes written to it (64-bit offset basis and prime).
struct Fnv(u64);

impl Write for Fnv {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        for b in s.bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        Ok(())
    }
}

/// The fingerprint of rendering `plan` for `scene` (the Debug text of each part, streamed
/// through the hash without being stored).
pub fn fingerprint(scene: &Scene, plan: &Plan) -> u64 {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let _ = write!(
        h,
        "{}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
        env!("CARGO_PKG_VERSION"),
        scene.render,
        scene.camera,
        scene.materials,
        scene.shapes,
        scene.lights,
        scene.ambient,
        scene.environment,
        plan.terms
    );
    h.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_its_published_test_vectors() {
        let hash = |s: &str| {
            let mut h = Fnv(0xcbf2_9ce4_8422_2325);
            h.write_str(s).unwrap();
            h.0
        };
        assert_eq!(hash(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(hash("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(hash("foobar"), 0x8594_4171_f739_67e8);
    }
}
