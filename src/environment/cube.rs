//! The cube map the wavelet environment basis lives on: 6 faces of N×N texels, their exact
//! solid angles, the texel of a direction, uniform points inside a texel with their Jacobian,
//! the cube's symmetries as texel permutations, and the resampling of a lat-long map onto it
//! as each texel's average radiance ([`MapSplat`], which keeps the map's power).
//!
//! Face f has major axis `AXES[f]` (+x, −x, +y, −y, +z, −z) and tangents `(TANGENTS[f])`: the
//! point (s, t) ∈ [−1, 1]² of the face is the direction `axis + s·U + t·V`, normalized. Texel
//! (i, j) of a face covers s ∈ [−1 + 2i/N, −1 + 2(i+1)/N] and t alike in j; its index in a
//! cube vector is `f·N² + j·N + i`.

use super::LatLong;
use glam::{DVec3, Mat3, Vec3};
use rayon::prelude::*;

/// The major axis of each face.
pub const AXES: [Vec3; 6] = [
    Vec3::X,
    Vec3::NEG_X,
    Vec3::Y,
    Vec3::NEG_Y,
    Vec3::Z,
    Vec3::NEG_Z,
];

/// The (U, V) tangents of each face: right-handed with the axis (U × V = axis).
pub const TANGENTS: [(Vec3, Vec3); 6] = [
    (Vec3::NEG_Z, Vec3::Y),
    (Vec3::Z, Vec3::Y),
    (Vec3::X, Vec3::NEG_Z),
    (Vec3::X, Vec3::Z),
    (Vec3::X, Vec3::Y),
    (Vec3::NEG_X, Vec3::Y),
];

/// The largest cube-map size (texels per face edge) the wavelet basis accepts.
pub const MAX_CUBE_SIZE: usize = 128;

/// The wavelet environment basis's knobs: the cube (`size`) and how many Haar coefficients each
/// pixel keeps (`threshold`, `kept`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaveletSettings {
    /// N, texels per face edge (a power of two).
    pub size: usize,
    /// A pixel keeps its largest coefficients until what it drops holds at most
    /// `threshold²` of its row's energy (squared norm over every coefficient and channel)…
    pub threshold: f32,
    /// … and at most `kept` of them.
    pub kept: usize,
    /// How many of each pixel's camera samples (the first ones) estimate the transport, one
    /// point per texel each: the render's cost is about `samples × 3N²` shadow rays per pixel.
    pub samples: u32,
}

impl WaveletSettings {
    /// The defaults: N = 32, threshold 0.03, 1024 kept, 16 samples (on the city scene at
    /// 320×240: 1.9% from `direct`, 380 coefficients per pixel; `cargo bench --bench wavelet`).
    pub const DEFAULT: WaveletSettings = WaveletSettings {
        size: 32,
        threshold: 0.03,
        kept: 1024,
        samples: 16,
    };

    pub fn cube(&self) -> Cube {
        Cube::new(self.size)
    }
}

/// A cube map's geometry: `size` texels per face edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cube {
    pub size: usize,
}

/// Where in the cube a texel is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Texel {
    pub face: usize,
    pub i: usize,
    pub j: usize,
}

impl Cube {
    /// A cube of `size` texels per face edge.
    ///
    /// # Panics
    /// If `size` is 0.
    pub fn new(size: usize) -> Self {
        assert!(size > 0, "a cube map needs at least one texel per edge");
        Cube { size }
    }

    /// The number of texels, 6N².
    pub fn texels(&self) -> usize {
        6 * self.size * self.size
    }

    /// The index of a texel in a cube vector.
    #[inline]
    pub fn index(&self, t: Texel) -> usize {
        (t.face * self.size + t.j) * self.size + t.i
    }

    /// The texel of an index.
    #[inline]
    pub fn texel(&self, index: usize) -> Texel {
        let n = self.size;
        Texel {
            face: index / (n * n),
            j: index / n % n,
            i: index % n,
        }
    }

    /// The face coordinates (s, t) of the texel's corner of least s and t, and its edge 2/N.
    #[inline]
    pub fn corner(&self, t: Texel) -> (f64, f64, f64) {
        let edge = 2.0 / self.size as f64;
        (-1.0 + t.i as f64 * edge, -1.0 + t.j as f64 * edge, edge)
    }

    /// The unit direction of face point (s, t).
    #[inline]
    pub fn direction(face: usize, s: f64, t: f64) -> DVec3 {
        let (u, v) = TANGENTS[face];
        (AXES[face].as_dvec3() + u.as_dvec3() * s + v.as_dvec3() * t).normalize()
    }

    /// The solid angle per unit face area at (s, t): `(1 + s² + t²)^(−3/2)`.
    #[inline]
    pub fn jacobian(s: f64, t: f64) -> f64 {
        let r2 = 1.0 + s * s + t * t;
        1.0 / (r2 * r2.sqrt())
    }

    /// The exact solid angle of a texel: with F(s, t) = atan(st / √(1 + s² + t²)), the solid
    /// angle of the face rectangle up to (s, t) from the face centre, it is F at the four
    /// corners with alternating signs. The texels' solid angles sum to 4π.
    pub fn solid_angle(&self, t: Texel) -> f64 {
        let (s0, t0, e) = self.corner(t);
        let f = |s: f64, t: f64| (s * t / (1.0 + s * s + t * t).sqrt()).atan();
        f(s0 + e, t0 + e) - f(s0, t0 + e) - f(s0 + e, t0) + f(s0, t0)
    }

    /// The unit direction through the centre of a texel.
    pub fn centre(&self, t: Texel) -> Vec3 {
        let (s, u, e) = self.corner(t);
        Self::direction(t.face, s + e / 2.0, u + e / 2.0).as_vec3()
    }

    /// The texel that direction `d` (not zero) points into: the face of its largest component
    /// (ties to the first in face order), the face point by central projection.
    #[inline]
    pub fn texel_of(&self, d: Vec3) -> Texel {
        let a = d.abs();
        let face = if a.x >= a.y && a.x >= a.z {
            if d.x >= 0.0 {
                0
            } else {
                1
            }
        } else if a.y >= a.z {
            if d.y >= 0.0 {
                2
            } else {
                3
            }
        } else if d.z >= 0.0 {
            4
        } else {
            5
        };
        let major = a.max_element();
        let (u, v) = TANGENTS[face];
        let n = self.size as f32;
        let cell = |c: f32| (((c / major + 1.0) * 0.5 * n) as usize).min(self.size - 1);
        Texel {
            face,
            i: cell(d.dot(u)),
            j: cell(d.dot(v)),
        }
    }

    /// The point of a texel at uniform `(u1, u2) ∈ [0, 1)²` (uniform in face area) and the
    /// weight that makes `g(ω) · weight` an unbiased estimate of `∫_texel g dω`: the texel's
    /// face area over the density in solid angle, `(2/N)² · J(s, t)`. In f32 (the renderer's
    /// precision; J's relative error is a few ulps).
    #[inline]
    pub fn sample(&self, t: Texel, (u1, u2): (f32, f32)) -> (Vec3, f32) {
        let e = 2.0 / self.size as f32;
        let s = -1.0 + (t.i as f32 + u1) * e;
        let v = -1.0 + (t.j as f32 + u2) * e;
        let (a, b) = TANGENTS[t.face];
        let r2 = 1.0 + s * s + v * v;
        let inverse = 1.0 / r2.sqrt();
        let d = (AXES[t.face] + a * s + b * v) * inverse;
        (d, e * e * inverse * inverse * inverse)
    }

    /// Whether `rotation` is a cube-map symmetry to within 1e-6 per entry, and if so its texel
    /// permutation into `permutation`: `(rotated)[k] = (unrotated)[permutation[k]]` for
    /// radiance arriving from `rotation · ω` when the map sends it from ω (the 24 rotations
    /// that map the cube onto itself permute its texels exactly). The buffer is reused.
    pub fn symmetry_into(&self, rotation: Mat3, permutation: &mut Vec<u32>) -> bool {
        let m = rotation.to_cols_array();
        if m.iter()
            .any(|v| v.abs() > 1e-6 && (v.abs() - 1.0).abs() > 1e-6)
        {
            return false;
        }
        let snapped = Mat3::from_cols_array(&m.map(|v| v.round()));
        if (snapped.determinant() - 1.0).abs() > 1e-6 {
            return false;
        }
        let inverse = snapped.transpose();
        permutation.clear();
        permutation.extend(
            (0..self.texels())
                .map(|k| self.index(self.texel_of(inverse * self.centre(self.texel(k)))) as u32),
        );
        true
    }
}

/// Row bands per [`MapSplat::splat_into`] call, each summed on its own and then added in band
/// order: a fixed split, so the result is the same whatever the thread count.
const SPLAT_BANDS: usize = 8;

/// A lat-long map of `width × height` texels prepared for resampling onto a cube: the centre
/// direction of every (sub-)texel and the exact solid angle of each (sub-)row.
///
/// Resampling splats each (sub-)texel's power `L · Ω` into the cube texel its (rotated) centre
/// falls in and divides by the cube texel's exact solid angle. So the map's power is kept
/// exactly (a sun keeps its power whatever the cube size), scaling by 2ᵏ is exact, and the
/// only error is where a texel's power lands: within one cube texel of where it belongs.
/// Each map texel is split into `sub × sub` sub-texels, enough that 4 or more of them span a
/// cube texel's edge.
#[derive(Clone, Debug)]
pub struct MapSplat {
    pub width: usize,
    pub height: usize,
    pub sub: usize,
    pub cube: Cube,
    directions: Vec<Vec3>,
    row_solid_angles: Vec<f64>,
    texel_solid_angles: Vec<f64>,
}

impl MapSplat {
    /// The splat of a `width × height` map onto `cube`.
    pub fn new(width: usize, height: usize, cube: Cube) -> Self {
        let size = cube.size;
        // A map texel is 2π/width wide at the equator, a cube texel ≈ π/(2N): `sub` so that
        // 4 sub-texels or more span a cube texel.
        let sub = (16 * size).div_ceil(width).clamp(1, 8);
        let (w, h) = (width * sub, height * sub);
        let directions = (0..h)
            .flat_map(|j| (0..w).map(move |i| LatLong::texel_direction(w, h, i, j)))
            .collect();
        let row_solid_angles = (0..h).map(|j| LatLong::row_solid_angle(w, h, j)).collect();
        MapSplat {
            width,
            height,
            sub,
            cube,
            directions,
            row_solid_angles,
            texel_solid_angles: (0..cube.texels())
                .map(|t| cube.solid_angle(cube.texel(t)))
                .collect(),
        }
    }

    /// The average radiance per cube texel of `map` (of this splat's size) rotated by
    /// `rotation` (radiance from ω arrives from `rotation · ω`), into `out` (6N² values);
    /// `bands` holds the per-band sums between calls. Summed in f64, rounded once.
    pub fn splat_into(
        &self,
        map: &LatLong,
        rotation: Mat3,
        bands: &mut Vec<Vec<[f64; 3]>>,
        out: &mut [Vec3],
    ) {
        let cube = self.cube;
        assert_eq!(
            (map.width, map.height),
            (self.width, self.height),
            "a splat of the map's size"
        );
        assert_eq!(out.len(), cube.texels(), "splat_into: one value per texel");
        let n = cube.texels();
        bands.resize_with(SPLAT_BANDS, Vec::new);
        let (w, h) = (self.width * self.sub, self.height * self.sub);
        let rows_per_band = h.div_ceil(SPLAT_BANDS);
        bands.par_iter_mut().enumerate().for_each(|(b, sums)| {
            sums.clear();
            sums.resize(n, [0.0; 3]);
            for j in b * rows_per_band..((b + 1) * rows_per_band).min(h) {
                let omega = self.row_solid_angles[j];
                let source = &map.data[(j / self.sub) * map.width..][..map.width];
                for (i, d) in self.directions[j * w..(j + 1) * w].iter().enumerate() {
                    let l = source[i / self.sub];
                    if l == Vec3::ZERO {
                        continue;
                    }
                    let t = cube.index(cube.texel_of(rotation * *d));
                    for c in 0..3 {
                        sums[t][c] += l[c] as f64 * omega;
                    }
                }
            }
        });
        for (t, o) in out.iter_mut().enumerate() {
            let mut sum = [0.0f64; 3];
            for band in bands.iter() {
                for c in 0..3 {
                    sum[c] += band[t][c];
                }
            }
            let omega = self.texel_solid_angles[t];
            *o = Vec3::new(
                (sum[0] / omega) as f32,
                (sum[1] / omega) as f32,
                (sum[2] / omega) as f32,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn solid_angles_sum_to_four_pi_and_match_the_jacobian() {
        for n in [1, 2, 8, 32] {
            let cube = Cube::new(n);
            let total: f64 = (0..cube.texels())
                .map(|k| cube.solid_angle(cube.texel(k)))
                .sum();
            assert!((total - 4.0 * PI).abs() < 1e-12, "N = {n}: {total}");
        }
        // A texel's solid angle against the midpoint rule on a fine grid (error O(h²)).
        let cube = Cube::new(4);
        let t = Texel {
            face: 2,
            i: 0,
            j: 3,
        };
        let (s0, t0, e) = cube.corner(t);
        let m = 400;
        let h = e / m as f64;
        let sum: f64 = (0..m * m)
            .map(|k| {
                let (a, b) = ((k % m) as f64 + 0.5, (k / m) as f64 + 0.5);
                Cube::jacobian(s0 + a * h, t0 + b * h) * h * h
            })
            .sum();
        assert!((sum / cube.solid_angle(t) - 1.0).abs() < 1e-5);
    }

    #[test]
    fn texels_round_trip_and_faces_are_right_handed() {
        let cube = Cube::new(16);
        for k in 0..cube.texels() {
            let t = cube.texel(k);
            assert_eq!(cube.index(t), k);
            assert_eq!(cube.texel_of(cube.centre(t)), t, "texel {k}");
        }
        for f in 0..6 {
            let (u, v) = TANGENTS[f];
            assert_eq!(u.cross(v), AXES[f], "face {f}");
        }
    }

    #[test]
    fn samples_stay_in_their_texel_and_weigh_its_solid_angle() {
        let cube = Cube::new(8);
        let t = Texel {
            face: 5,
            i: 7,
            j: 2,
        };
        let m = 64;
        let mut total = 0.0f64;
        for k in 0..m * m {
            let u = (
                ((k % m) as f32 + 0.5) / m as f32,
                ((k / m) as f32 + 0.5) / m as f32,
            );
            let (d, w) = cube.sample(t, u);
            assert_eq!(cube.texel_of(d), t);
            assert!((d.length() - 1.0).abs() < 1e-6);
            total += w as f64;
        }
        assert!((total / (m * m) as f64 / cube.solid_angle(t) - 1.0).abs() < 1e-4);
    }

    /// The 24 cube rotations are symmetries; their permutations move each texel's centre where
    /// the rotation moves it; a rotation by 10° is none.
    #[test]
    fn cube_rotations_permute_texels() {
        let cube = Cube::new(4);
        let r = Mat3::from_axis_angle(Vec3::Y, std::f32::consts::FRAC_PI_2);
        let mut p = Vec::new();
        assert!(
            cube.symmetry_into(r, &mut p),
            "90° about y maps the cube onto itself"
        );
        let mut seen = p.clone();
        seen.sort();
        assert!(
            seen.iter().enumerate().all(|(k, &v)| v as usize == k),
            "a permutation"
        );
        for (k, &from) in p.iter().enumerate() {
            let moved = r * cube.centre(cube.texel(from as usize));
            assert!((moved - cube.centre(cube.texel(k))).length() < 1e-5);
        }
        let r = Mat3::from_axis_angle(Vec3::ONE.normalize(), 120f32.to_radians());
        assert!(cube.symmetry_into(r, &mut p), "120° about the diagonal");
        assert!(!cube.symmetry_into(Mat3::from_rotation_y(10f32.to_radians()), &mut p));
        let mirror = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0));
        assert!(!cube.symmetry_into(mirror, &mut p), "a mirror");
    }

    /// The splat keeps a map's power exactly (a constant, and a sun of one texel, whatever
    /// the cube size), gives a constant map texel averages within the rim of sub-texels that
    /// land next door, and is bit-exact under scaling by 2ᵏ.
    #[test]
    fn the_splat_keeps_power() {
        let mut map = LatLong::constant(256, 128, Vec3::splat(0.5));
        map.data[40 * 256 + 77] = Vec3::new(3e4, 2e4, 1e4);
        let power = |m: &LatLong| -> f64 {
            (0..m.data.len())
                .map(|k| m.data[k].x as f64 * m.texel_solid_angle(k / m.width))
                .sum()
        };
        for n in [4, 16, 64] {
            let cube = Cube::new(n);
            let splat = MapSplat::new(map.width, map.height, cube);
            let mut out = vec![Vec3::ZERO; cube.texels()];
            let mut bands = Vec::new();
            let rotation = Mat3::from_axis_angle(Vec3::new(0.3, 1.0, -0.2).normalize(), 0.7);
            splat.splat_into(&map, rotation, &mut bands, &mut out);
            let total: f64 = (0..cube.texels())
                .map(|k| out[k].x as f64 * cube.solid_angle(cube.texel(k)))
                .sum();
            // f64 sums, one f32 rounding per texel: 1e-6 relative.
            assert!((total / power(&map) - 1.0).abs() < 1e-6, "N = {n}: {total}");
            let scaled = LatLong {
                data: map.data.iter().map(|v| *v * 8.0).collect(),
                ..map.clone()
            };
            let mut out8 = vec![Vec3::ZERO; cube.texels()];
            splat.splat_into(&scaled, rotation, &mut bands, &mut out8);
            assert!(
                out.iter().zip(&out8).all(|(a, b)| *a * 8.0 == *b),
                "2³ exactly"
            );
        }
        // A constant map at N = 4 (16 map texels or more across a cube texel): each texel's
        // average is the constant to within its rim, a 4/16 share of it at the most.
        let constant = LatLong::constant(256, 128, Vec3::ONE);
        let cube = Cube::new(4);
        let mut out = vec![Vec3::ZERO; cube.texels()];
        MapSplat::new(256, 128, cube).splat_into(
            &constant,
            Mat3::IDENTITY,
            &mut Vec::new(),
            &mut out,
        );
        assert!(out.iter().all(|v| (v.x - 1.0).abs() < 0.25), "{out:?}");
    }
}
