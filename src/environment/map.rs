//! Equirectangular (lat-long) radiance maps, oriented as docs/format.md and Mitsuba 3's
//! `envmap`: texel (i, j) of a W×H map, row 0 at the top, has its centre at u = (i + ½)/W,
//! v = (j + ½)/H, φ = 2πu, θ = πv, and holds the radiance arriving from
//! `(sin φ sin θ, cos θ, −cos φ sin θ)`: u = 0 faces −z, u = ¼ faces +x, the top row faces +y.

use super::texel::{fast_texels, LANES, UNDECIDED};
use glam::Vec3;
use std::f64::consts::PI;

/// The most texels [`LatLong::box_average`] reads along each axis of its square.
pub const BOX_TEXELS: usize = 32;

/// The texels from `floor(a)` to `ceil(b)` along one axis, in groups of `stride` so that at most
/// [`BOX_TEXELS`] are read.
struct Spans {
    first: i64,
    count: i64,
    stride: i64,
}

fn spans(a: f64, b: f64) -> Spans {
    let first = a.floor() as i64;
    let count = ((b.ceil() as i64) - first).max(1);
    let stride = (count + BOX_TEXELS as i64 - 1) / BOX_TEXELS as i64;
    Spans {
        first,
        count,
        stride,
    }
}

impl Spans {
    /// Each group's representative texel (its middle one, wrapped modulo `size` if `wrap`,
    /// else clamped) with the part `(from, to)` of `[a, b]` the group overlaps.
    fn iter(
        &self,
        a: f64,
        b: f64,
        wrap: bool,
        size: usize,
    ) -> impl Iterator<Item = (usize, (f64, f64))> + '_ {
        let n = size as i64;
        let groups = (self.count + self.stride - 1) / self.stride;
        (0..groups).filter_map(move |g| {
            let start = self.first + g * self.stride;
            let (from, to) = ((start as f64).max(a), ((start + self.stride) as f64).min(b));
            if to <= from {
                return None;
            }
            let middle = (start + self.stride / 2).min(self.first + self.count - 1);
            let texel = if wrap {
                middle.rem_euclid(n)
            } else {
                middle.clamp(0, n - 1)
            };
            Some((texel as usize, (from, to)))
        })
    }
}

/// A lat-long map of RGB radiance, row-major, row 0 at the top (+y).
#[derive(Clone, Debug, PartialEq)]
pub struct LatLong {
    pub width: usize,
    pub height: usize,
    pub data: Vec<Vec3>,
}

impl LatLong {
    /// A map of `width × height` texels, all `value`.
    pub fn constant(width: usize, height: usize, value: Vec3) -> Self {
        LatLong {
            width,
            height,
            data: vec![value; width * height],
        }
    }

    /// A map whose texel (i, j) is `f(direction of its centre)`.
    pub fn from_fn(width: usize, height: usize, f: impl Fn(Vec3) -> Vec3) -> Self {
        let mut data = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                data.push(f(Self::texel_direction(width, height, i, j)));
            }
        }
        LatLong {
            width,
            height,
            data,
        }
    }

    /// The unit direction through the centre of texel (i, j).
    pub fn texel_direction(width: usize, height: usize, i: usize, j: usize) -> Vec3 {
        direction_of(
            (i as f64 + 0.5) / width as f64,
            (j as f64 + 0.5) / height as f64,
        )
    }

    /// The exact solid angle of a texel in row `j`: Δφ · (cos θ_top − cos θ_bottom). The
    /// solid angles of all texels sum to 4π.
    pub fn texel_solid_angle(&self, j: usize) -> f64 {
        let (top, bottom) = (
            PI * j as f64 / self.height as f64,
            PI * (j + 1) as f64 / self.height as f64,
        );
        2.0 * PI / self.width as f64 * (top.cos() - bottom.cos())
    }

    /// The texel holding the radiance that arrives from unit direction `d` (nearest texel).
    pub fn texel_of(&self, d: Vec3) -> (usize, usize) {
        let (u, v) = uv_of(d);
        let i = ((u * self.width as f64) as usize).min(self.width - 1);
        let j = ((v * self.height as f64) as usize).min(self.height - 1);
        (i, j)
    }

    /// The radiance arriving from unit direction `d` (nearest texel: the map at full resolution).
    pub fn lookup(&self, d: Vec3) -> Vec3 {
        let (i, j) = self.texel_of(d);
        self.data[j * self.width + i]
    }

    /// The map averaged over the square of directions of half-width `half_width` (radians)
    /// about unit direction `d`: `∫ L dω / ∫ dω` over the texels the square overlaps, each
    /// weighted by the exact solid angle of its overlap (the square spans `±half_width` in θ
    /// and `±half_width / sin θ` in φ, at most the whole circle). A linear function of the
    /// texels with weights that sum to 1. Half-width 0 is [`LatLong::lookup`], bit for bit.
    /// Past [`BOX_TEXELS`] texels along an axis, groups of texels are represented by their
    /// middle one (weighted by the group's overlap), so the cost stays bounded.
    pub fn box_average(&self, d: Vec3, half_width: f32) -> Vec3 {
        if half_width <= 0.0 {
            return self.lookup(d);
        }
        let (u, v) = uv_of(d);
        let (w, h) = (self.width as f64, self.height as f64);
        let half = half_width as f64;
        let sin = (PI * v).sin().max(1e-9);
        let (y0, y1) = (((v - half / PI) * h).max(0.0), ((v + half / PI) * h).min(h));
        let du = (half / (2.0 * PI * sin)).min(0.5);
        let (x0, x1) = ((u - du) * w, (u + du) * w);
        let mut sum = glam::DVec3::ZERO;
        let mut total = 0.0;
        let (rows, columns) = (spans(y0, y1), spans(x0, x1));
        for (j, (ya, yb)) in rows.iter(y0, y1, false, self.height) {
            // The exact solid angle per unit φ of rows y..y' is cos θ(y) − cos θ(y').
            let row_weight = (PI * ya / h).cos() - (PI * yb / h).cos();
            for (i, (xa, xb)) in columns.iter(x0, x1, true, self.width) {
                let weight = row_weight * (xb - xa);
                sum += self.data[j * self.width + i].as_dvec3() * weight;
                total += weight;
            }
        }
        if total <= 0.0 {
            return self.lookup(d);
        }
        (sum / total).as_vec3()
    }

    /// `out[k] = self.lookup(dirs[k])`, bit for bit, 2–3× faster for many directions: the
    /// texels are found eight at a time by polynomial angles, and by [`LatLong::texel_of`]
    /// where those could be off by one texel (see `texel.rs`).
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn lookup_many(&self, dirs: &[Vec3], out: &mut [Vec3]) {
        assert_eq!(dirs.len(), out.len(), "lookup_many: slice lengths differ");
        if self.data.len() >= UNDECIDED as usize {
            // Texel indices would not fit the batch's u32 answers: all exact.
            for (o, d) in out.iter_mut().zip(dirs) {
                *o = self.lookup(*d);
            }
            return;
        }
        let mut batches = dirs.chunks_exact(LANES).zip(out.chunks_exact_mut(LANES));
        for (d, o) in &mut batches {
            let d: &[Vec3; LANES] = d.try_into().expect("a whole batch");
            for ((o, d), index) in o
                .iter_mut()
                .zip(d)
                .zip(fast_texels(d, self.width, self.height))
            {
                *o = if index == UNDECIDED {
                    self.lookup(*d)
                } else {
                    self.data[index as usize]
                };
            }
        }
        let done = dirs.len() - dirs.len() % LANES;
        for (o, d) in out[done..].iter_mut().zip(&dirs[done..]) {
            *o = self.lookup(*d);
        }
    }
}

/// The direction of lat-long coordinates (u, v) ∈ [0, 1]².
pub fn direction_of(u: f64, v: f64) -> Vec3 {
    let (phi, theta) = (2.0 * PI * u, PI * v);
    Vec3::new(
        (phi.sin() * theta.sin()) as f32,
        theta.cos() as f32,
        (-phi.cos() * theta.sin()) as f32,
    )
}

/// The lat-long coordinates (u, v) ∈ [0, 1)² × [0, 1] of unit direction `d`.
pub fn uv_of(d: Vec3) -> (f64, f64) {
    let (x, y, z) = (d.x as f64, d.y as f64, d.z as f64);
    let theta = y.clamp(-1.0, 1.0).acos();
    let mut phi = x.atan2(-z); // sin φ ∝ x, cos φ ∝ −z
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    ((phi / (2.0 * PI)).min(1.0 - f64::EPSILON), theta / PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_matches_the_format() {
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-6;
        assert!(close(direction_of(0.0, 0.5), -Vec3::Z), "u = 0 faces −z");
        assert!(close(direction_of(0.25, 0.5), Vec3::X), "u = 0.25 faces +x");
        assert!(
            close(direction_of(0.5, 0.5), Vec3::Z),
            "centre column faces +z"
        );
        assert!(
            close(direction_of(0.75, 0.5), -Vec3::X),
            "u = 0.75 faces −x"
        );
        assert!(close(direction_of(0.3, 0.0), Vec3::Y), "top row faces +y");
    }

    #[test]
    fn texel_round_trip_and_solid_angles() {
        let map = LatLong::constant(64, 32, Vec3::ONE);
        for j in 0..32 {
            for i in 0..64 {
                assert_eq!(map.texel_of(LatLong::texel_direction(64, 32, i, j)), (i, j));
            }
        }
        let total: f64 = (0..32).map(|j| map.texel_solid_angle(j) * 64.0).sum();
        assert!((total - 4.0 * PI).abs() < 1e-12, "{total}");
    }
}
