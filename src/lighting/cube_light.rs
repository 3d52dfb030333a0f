//! The environment as the wavelet basis meets it: each cube-map texel's average radiance
//! (rotated, scaled), Haar-transformed per face. Computed once per lighting; the buffers are
//! kept, so that a relighter computing one per frame allocates nothing after the first.

use super::EnvironmentSetting;
use crate::environment::{haar, Cube, LatLong, MapSplat};
use glam::{Mat3, Vec3};
use std::sync::Arc;

/// A light vector on a cube and the buffers it is computed in.
#[derive(Clone, Debug, Default)]
pub struct CubeLight {
    /// The Haar coefficients, 6N², RGB and a 4th lane of 0 (records of 16 bytes).
    pub coefficients: Vec<[f32; 4]>,
    /// The map the splat was prepared for, and the splat (rebuilt for another map or cube).
    splat: Option<(Arc<LatLong>, MapSplat)>,
    bands: Vec<Vec<[f64; 3]>>,
    texels: Vec<Vec3>,
    unrotated: Vec<Vec3>,
    permutation: Vec<u32>,
    wide: Vec<[f64; 3]>,
    scratch: Vec<[f64; 3]>,
}

impl CubeLight {
    /// Computes the light vector of `env` on `cube` (`size` a power of two): zero when
    /// disabled; else each cube texel's average radiance of the rotated map
    /// ([`MapSplat`]: the map's power kept exactly) or, when the rotation maps the cube onto
    /// itself, the unrotated averages permuted (exact: a 90° turn moves texels, nothing
    /// else); times the scale; Haar-transformed per face in f64 and rounded once.
    ///
    /// # Panics
    /// If `env` has no map (the wavelet basis is made only for map environments).
    pub fn compute(&mut self, env: &EnvironmentSetting, cube: Cube) {
        let n = cube.texels();
        self.coefficients.resize(n, [0.0; 4]);
        if !env.enabled {
            self.coefficients.fill([0.0; 4]);
            return;
        }
        let map = env.map.as_ref().expect("a wavelet basis lights from a map");
        let fresh = match &self.splat {
            Some((m, s)) => !Arc::ptr_eq(m, map) || s.cube != cube,
            None => true,
        };
        if fresh {
            self.splat = Some((map.clone(), MapSplat::new(map.width, map.height, cube)));
        }
        let (_, splat) = self.splat.as_ref().expect("prepared above");
        self.texels.resize(n, Vec3::ZERO);
        if cube.symmetry_into(env.rotation, &mut self.permutation) {
            self.unrotated.resize(n, Vec3::ZERO);
            splat.splat_into(map, Mat3::IDENTITY, &mut self.bands, &mut self.unrotated);
            for (t, &p) in self.texels.iter_mut().zip(&self.permutation) {
                *t = self.unrotated[p as usize];
            }
        } else {
            splat.splat_into(map, env.rotation, &mut self.bands, &mut self.texels);
        }
        let scale = env.scale as f64;
        self.wide.clear();
        self.wide.extend(
            self.texels
                .iter()
                .map(|t| t.as_dvec3().to_array().map(|v| v * scale)),
        );
        haar::forward(&mut self.wide, cube.size, &mut self.scratch);
        for (c, w) in self.coefficients.iter_mut().zip(&self.wide) {
            *c = [w[0] as f32, w[1] as f32, w[2] as f32, 0.0];
        }
    }
}
