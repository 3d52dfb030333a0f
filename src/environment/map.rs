//! Equirectangular (lat-long) radiance maps, oriented as docs/format.md and Mitsuba 3's
//! `envmap`: texel (i, j) of a W×H map, row 0 at the top, has its centre at u = (i + ½)/W,
//! v = (j + ½)/H, φ = 2πu, θ = πv, and holds the radiance arriving from
//! `(sin φ sin θ, cos θ, −cos φ sin θ)`: u = 0 faces −z, u = ¼ faces +x, the top row faces +y.

use super::box_lanes;
use super::texel::{fast_texels, fast_uv, LANES, UNDECIDED};
use glam::Vec3;
use std::f64::consts::PI;

/// The most texels [`LatLong::box_average`] reads along each axis of its square.
const BOX_TEXELS: usize = 16;

/// The texels from `floor(a)` to `ceil(b)` along one axis, in groups of `stride` so that at most
/// [`BOX_TEXELS`] are read.
struct Spans {
    a: f64,
    b: f64,
    first: i64,
    count: i64,
    stride: i64,
}

fn spans(a: f64, b: f64) -> Spans {
    let first = a.floor() as i64;
    let count = ((b.ceil() as i64) - first).max(1);
    let stride = (count + BOX_TEXELS as i64 - 1) / BOX_TEXELS as i64;
    Spans {
        a,
        b,
        first,
        count,
        stride,
    }
}

impl Spans {
    /// Each group's representative texel (its middle one, wrapped modulo `size` if `wrap`,
    /// else clamped) with the part `(from, to)` of `[a, b]` the group overlaps.
    fn iter(&self, wrap: bool, size: usize) -> impl Iterator<Item = (usize, (f64, f64))> + '_ {
        let (a, b) = (self.a, self.b);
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
        Self::row_solid_angle(self.width, self.height, j)
    }

    /// [`texel_solid_angle`](Self::texel_solid_angle) of a `width × height` map, without one.
    pub fn row_solid_angle(width: usize, height: usize, j: usize) -> f64 {
        let (top, bottom) = (
            PI * j as f64 / height as f64,
            PI * (j + 1) as f64 / height as f64,
        );
        2.0 * PI / width as f64 * (top.cos() - bottom.cos())
    }

    /// The texel holding the radiance that arrives from unit direction `d` (nearest texel).
    pub fn texel_of(&self, d: Vec3) -> (usize, usize) {
        let (u, v) = uv_of(d);
        let i = ((u * self.width as f64) as usize).min(self.width - 1);
        let j = ((v * self.height as f64) as usize).min(self.height - 1);
        (i, j)
    }

    /// The share of the map's power (luminance × solid angle) that arrives from its brightest
    /// texels covering `fraction` of the sphere's solid angle (the texel that crosses the mark
    /// counts by the part inside it): about `fraction` for a uniform map, near 1 for a sun.
    /// 0 for a black map.
    pub fn power_share(&self, fraction: f64) -> f64 {
        let rows: Vec<f64> = (0..self.height)
            .map(|j| self.texel_solid_angle(j))
            .collect();
        let mut texels: Vec<(f64, f64)> = (0..self.data.len())
            .map(|k| {
                let luminance = super::LUMINANCE.dot(self.data[k]) as f64;
                (luminance, rows[k / self.width])
            })
            .collect();
        let total: f64 = texels.iter().map(|(l, o)| l * o).sum();
        if total <= 0.0 {
            return 0.0;
        }
        texels.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut left = fraction * 4.0 * PI;
        let mut power = 0.0;
        for (l, o) in texels {
            let take = o.min(left);
            power += l * take;
            left -= take;
            if left <= 0.0 {
                break;
            }
        }
        power / total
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
    /// Within 2×2 texels each row's solid angle is taken to first order in θ (off by under
    /// 2·10⁻⁶ relative); past 16 texels along an axis, groups of texels are represented by
    /// their middle one (weighted by the group's overlap), so the cost stays bounded.
    pub fn box_average(&self, d: Vec3, half_width: f32) -> Vec3 {
        if half_width <= 0.0 {
            return self.lookup(d);
        }
        self.box_at(uv_of(d), d.y, half_width)
    }

    /// `out[k]` = the average over the square of half-width `half_widths[k]` about `dirs[k]`,
    /// as [`LatLong::box_average`] but with the square's centre from the polynomial angles of
    /// `texel.rs` (within 2.5·10⁻⁸ rad, eight directions at a time), which moves its edges by
    /// no more than that; a half-width of 0 is still [`LatLong::lookup`], bit for bit.
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn box_average_many(&self, dirs: &[Vec3], half_widths: &[f32], out: &mut [Vec3]) {
        assert!(
            dirs.len() == out.len() && dirs.len() == half_widths.len(),
            "box_average_many: slice lengths differ"
        );
        let mut batches = dirs.chunks_exact(LANES);
        for (b, d) in (&mut batches).enumerate() {
            let d: &[Vec3; LANES] = d.try_into().expect("a whole batch");
            let range = b * LANES..(b + 1) * LANES;
            let widths = &half_widths[range.clone()];
            if widths.iter().all(|&w| w <= 0.0) {
                // Points only (one sample per pixel): the batched exact lookup.
                self.lookup_many(d, &mut out[range]);
                continue;
            }
            let (u, v) = fast_uv(d);
            let out = &mut out[range];
            // Squares within 2×2 texels four at a time (the same values bit for bit), the
            // others one by one.
            let mut done = 0;
            for at in (0..LANES).step_by(box_lanes::WIDTH) {
                let lanes = at..at + box_lanes::WIDTH;
                let ys = std::array::from_fn(|k| d[at + k].y);
                let lanes_done = box_lanes::box_2x2(
                    self,
                    u[lanes.clone()].try_into().expect("four lanes"),
                    v[lanes.clone()].try_into().expect("four lanes"),
                    &ys,
                    widths[lanes.clone()].try_into().expect("four lanes"),
                    (&mut out[lanes]).try_into().expect("four lanes"),
                );
                done |= lanes_done.unwrap_or(0) << at;
            }
            for k in (0..LANES).filter(|k| done & (1 << k) == 0) {
                out[k] = if widths[k] <= 0.0 {
                    self.lookup(d[k])
                } else {
                    self.box_at((u[k], v[k]), d[k].y, widths[k])
                };
            }
        }
        let done = dirs.len() - dirs.len() % LANES;
        for i in done..dirs.len() {
            out[i] = self.box_average(dirs[i], half_widths[i]);
        }
    }

    /// Texel (column `i`, row `j`) of a footprint: the row clamped to the map, the column
    /// (within one width of it, as a footprint's are) wrapped by one comparison, not a
    /// division.
    #[inline(always)]
    pub(super) fn texel_near(&self, j: i64, i: i64) -> Vec3 {
        let j = j.clamp(0, self.height as i64 - 1) as usize;
        let n = self.width as i64;
        let i = if i < 0 {
            i + n
        } else if i >= n {
            i - n
        } else {
            i
        };
        self.data[j * self.width + i as usize]
    }

    /// The box average about the direction at `(u, v)` whose y component is `y`.
    #[inline(always)]
    fn box_at(&self, (u, v): (f64, f64), y: f32, half_width: f32) -> Vec3 {
        let (w, h) = (self.width as f64, self.height as f64);
        let half = half_width as f64;
        // sin θ from the direction itself (θ = acos y), cheaper than sin(πv).
        let y = (y as f64).clamp(-1.0, 1.0);
        let sin = (1.0 - y * y).sqrt().max(1e-9);
        // The square in texel units: rows y0..y1, columns x0..x1 (x0 > −w: du ≤ w/2).
        let (cy, cx) = (v * h, u * w);
        let dv = half * (h / PI);
        let du = (half * (w / (2.0 * PI)) / sin).min(0.5 * w);
        let (y0, y1) = ((cy - dv).max(0.0), (cy + dv).min(h));
        let (x0, x1) = (cx - du, cx + du);
        // Floors by truncation of non-negative values (no libm call).
        let j0 = y0 as i64;
        let i0 = (x0 + w) as i64 - self.width as i64;
        let (row_split, column_split) = ((j0 + 1) as f64, (i0 + 1) as f64);
        // Columns here lie within one width of the map (x0 > −w, x1 < 2w).
        let texel = |j: i64, i: i64| self.texel_near(j, i).as_dvec3();
        if y1 <= row_split + 1.0 && x1 <= column_split + 1.0 {
            // A square within 2×2 texels (most footprints; one texel is the case where the
            // second row's and column's overlaps are 0, and gives that texel exactly): the
            // overlaps directly, without branches, and each row's solid angle per unit φ,
            // ∫ sin θ dθ over its part, as its length times sin θ at its middle by the
            // first-order expansion about the centre (θ_c, with sin θ_c = `sin`,
            // cos θ_c = y): off by under (Δθ)²/2 relative, 2e-6 for a square two texels of a
            // 1024-row map high.
            let theta_c = PI * v;
            let (ya, yb) = (y1.min(row_split), y0.max(row_split));
            let row = |from: f64, to: f64| {
                let length = (to - from).max(0.0);
                length * (sin + y * (PI * (from + to) / (2.0 * h) - theta_c))
            };
            let (r0, r1) = (row(y0, ya), row(yb, y1));
            let (c0, c1) = (x1.min(column_split) - x0, (x1 - column_split).max(0.0));
            let sum = (texel(j0, i0) * c0 + texel(j0, i0 + 1) * c1) * r0
                + (texel(j0 + 1, i0) * c0 + texel(j0 + 1, i0 + 1) * c1) * r1;
            let total = (r0 + r1) * (c0 + c1);
            if total > 0.0 {
                return (sum * (1.0 / total)).as_vec3();
            }
            return texel(j0, i0).as_vec3();
        }
        let mut sum = glam::DVec3::ZERO;
        let mut total = 0.0;
        let (rows, columns) = (spans(y0, y1), spans(x0, x1));
        for (j, (ya, yb)) in rows.iter(false, self.height) {
            // The exact solid angle per unit φ of rows y..y' is cos θ(y) − cos θ(y'); within
            // one row it is a common factor, which the normalisation cancels.
            let row_weight = if rows.count == 1 {
                1.0
            } else {
                (PI * ya / h).cos() - (PI * yb / h).cos()
            };
            for (i, (xa, xb)) in columns.iter(true, self.width) {
                let weight = row_weight * (xb - xa);
                sum += self.data[j * self.width + i].as_dvec3() * weight;
                total += weight;
            }
        }
        if total <= 0.0 {
            // No overlap at all (a square of zero area): the texel under the centre.
            let i = ((u * w) as usize).min(self.width - 1);
            let j = ((v * h) as usize).min(self.height - 1);
            return self.data[j * self.width + i];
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

    /// A 37×19 map of distinct texels, and directions with footprints of many sizes: about
    /// the seam (u near 0 and 1), near both poles, on texel edges, and scattered.
    fn footprint_cases() -> (LatLong, Vec<Vec3>, Vec<f32>) {
        let (w, h) = (37, 19);
        let map = LatLong {
            width: w,
            height: h,
            data: (0..w * h)
                .map(|k| Vec3::new(1.0 + k as f32, 0.25 * (k % 11) as f32, 1e3 / (1 + k) as f32))
                .collect(),
        };
        let mut dirs = Vec::new();
        for k in 0..4000 {
            let t = k as f64;
            let u = match k % 4 {
                0 => (t * 0.618034).fract(),
                1 => 1e-7 * (k % 13) as f64,
                2 => 1.0 - 1e-7 * (k % 13) as f64,
                _ => ((k % 37) as f64) / 37.0,
            };
            let v = match k % 5 {
                0 => 1e-4 * (k % 7) as f64,
                1 => 1.0 - 1e-4 * (k % 7) as f64,
                2 => ((k % 19) as f64) / 19.0,
                _ => (t * 0.414214).fract(),
            };
            dirs.push(direction_of(u, v));
        }
        let widths = (0..dirs.len())
            .map(|k| match k % 6 {
                0 => 0.0,
                1 => 1e-6,
                2 => 0.02 * (k % 5) as f32,
                3 => 0.05,
                4 => 0.3,
                _ => 2.0,
            })
            .collect();
        (map, dirs, widths)
    }

    #[test]
    fn four_lanes_of_squares_are_the_scalar_squares_bit_for_bit() {
        let (map, dirs, widths) = footprint_cases();
        let mut lanes = 0;
        for (d, h) in dirs.chunks_exact(LANES).zip(widths.chunks_exact(LANES)) {
            let d: &[Vec3; LANES] = d.try_into().unwrap();
            let (u, v) = fast_uv(d);
            for at in (0..LANES).step_by(box_lanes::WIDTH) {
                let r = at..at + box_lanes::WIDTH;
                let ys = std::array::from_fn(|k| d[at + k].y);
                let mut out = [Vec3::NAN; box_lanes::WIDTH];
                let u4 = u[r.clone()].try_into().unwrap();
                let v4 = v[r.clone()].try_into().unwrap();
                let h4 = h[r.clone()].try_into().unwrap();
                let Some(done) = box_lanes::box_2x2(&map, u4, v4, &ys, h4, &mut out) else {
                    return; // no AVX: nothing but the scalar path
                };
                for k in 0..box_lanes::WIDTH {
                    if done & (1 << k) == 0 {
                        assert!(out[k].is_nan(), "a lane not done is left alone");
                        continue;
                    }
                    assert!(h[at + k] > 0.0, "a point lane is the lookup's");
                    let want = map.box_at((u[at + k], v[at + k]), ys[k], h[at + k]);
                    assert_eq!(
                        out[k].to_array().map(f32::to_bits),
                        want.to_array().map(f32::to_bits),
                        "direction {:?}, half-width {}",
                        d[at + k],
                        h[at + k]
                    );
                    lanes += 1;
                }
            }
        }
        // The lanes did the work: every square of half-width 1e-6 away from the poles lies
        // within 2×2 texels, and those are a sixth of the cases (k % 6 = 1) times the three
        // fifths of the rows not at a pole (k % 5 ≥ 2, less the v = 0 of k % 19 = 0): just
        // under a tenth, so at least a twelfth of all lanes.
        assert!(lanes >= dirs.len() / 12, "{lanes} of {} lanes", dirs.len());
    }

    #[test]
    fn many_squares_are_each_square_bit_for_bit() {
        let (map, dirs, widths) = footprint_cases();
        // A tail past the last whole batch too.
        let (dirs, widths) = (&dirs[..dirs.len() - 3], &widths[..widths.len() - 3]);
        let mut many = vec![Vec3::NAN; dirs.len()];
        map.box_average_many(dirs, widths, &mut many);
        let whole = dirs.len() - dirs.len() % LANES;
        for (b, d) in dirs[..whole].chunks_exact(LANES).enumerate() {
            let (u, v) = fast_uv(d.try_into().unwrap());
            for k in 0..LANES {
                let i = b * LANES + k;
                let want = if widths[i] <= 0.0 {
                    map.lookup(d[k])
                } else {
                    map.box_at((u[k], v[k]), d[k].y, widths[i])
                };
                assert_eq!(
                    many[i].to_array().map(f32::to_bits),
                    want.to_array().map(f32::to_bits)
                );
            }
        }
        for i in whole..dirs.len() {
            let want = map.box_average(dirs[i], widths[i]);
            assert_eq!(
                many[i].to_array().map(f32::to_bits),
                want.to_array().map(f32::to_bits)
            );
        }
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
