//! The wavelet environment transport of a basis (`[environment] basis = "wavelet"`): for each
//! pixel a sparse row over the Haar coefficients of a cube map of 6N² texels, the row of the
//! transport `∫_texel f cosθ V dω` (with the path's prefix) transformed per face
//! (`environment/haar.rs`) and cut to its largest coefficients. The relit pixel is the row's dot
//! product with the lighting's own Haar coefficients ([`crate::lighting::CubeLight`]): a sparse
//! matrix times a dense vector, linear in the lighting.

use super::Precision;
use crate::environment::WaveletSettings;
use crate::error::{Error, Result};
use half::f16;
use rayon::prelude::*;

/// The cut of one row of `coefficients` (key, RGB value; keys ascending): into `order` (its
/// buffer, reused) go the keys of the `kept` largest by energy, the squared norm over RGB
/// (ties by key), less the smallest of them while everything left out holds at most
/// `threshold²` of the row's energy, as (energy, key) in ascending key order. So the relit
/// error of the row is at most `threshold · |row| · |light|` (Cauchy–Schwarz), or what the
/// cap `kept` leaves out.
pub fn select_largest(
    coefficients: impl IntoIterator<Item = (u32, [f64; 3])>,
    threshold: f32,
    kept: usize,
    order: &mut Vec<(f64, u32)>,
) {
    order.clear();
    for (key, v) in coefficients {
        let e = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        if e > 0.0 {
            order.push((e, key));
        }
    }
    let energy: f64 = order.iter().map(|(e, _)| e).sum();
    let by_energy = |a: &(f64, u32), b: &(f64, u32)| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1));
    if order.len() > kept {
        order.select_nth_unstable_by(kept, by_energy);
        order.truncate(kept);
    }
    order.sort_unstable_by(by_energy);
    let kept_energy: f64 = order.iter().map(|(e, _)| e).sum();
    let allowed = (threshold as f64).powi(2) * energy;
    let mut dropped = energy - kept_energy;
    while let Some(&(e, _)) = order.last() {
        if dropped + e > allowed {
            break;
        }
        dropped += e;
        order.pop();
    }
    order.sort_unstable_by_key(|&(_, k)| k);
}

/// The sparse transport: pixel p (row-major) owns entries `rows[p]..rows[p + 1]`, each a
/// record `[r, g, b, index]` of its RGB value and its coefficient index (`< 6N²`, ascending
/// within a row) as the bits of an f32 ([`entry`], [`index`]): 16 bytes read as one stream.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveletTransport {
    pub settings: WaveletSettings,
    pub rows: Vec<u64>,
    pub entries: Vec<[f32; 4]>,
}

/// The record of coefficient `index` with value `v`.
#[inline]
pub fn entry(index: u32, v: [f32; 3]) -> [f32; 4] {
    [v[0], v[1], v[2], f32::from_bits(index)]
}

/// The coefficient index of a record.
#[inline]
pub fn index(entry: &[f32; 4]) -> u32 {
    entry[3].to_bits()
}

/// A transport's entries as the relight reads them: its own f32 records, or the same packed
/// into 8 bytes, `[r, g, b, index]` as f16 bits and a u16 (cubes of up to 65536 texels, N ≤ 64).
#[derive(Clone, Copy, Debug)]
pub enum Entries<'a> {
    F32(&'a [[f32; 4]]),
    F16(&'a [[u16; 4]]),
}

impl WaveletTransport {
    /// The entries of pixel `p`.
    #[inline]
    pub fn row(&self, p: usize) -> std::ops::Range<usize> {
        self.rows[p] as usize..self.rows[p + 1] as usize
    }

    /// The number of stored coefficients.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Bytes a relight in `precision` reads: 8 per row offset, and 16 per entry in f32 (the
    /// records held in memory) or 8 in f16 ([`pack_f16`](Self::pack_f16)).
    pub fn bytes(&self, precision: Precision) -> usize {
        let record = match precision {
            Precision::F32 => 16,
            Precision::F16 => 8,
        };
        self.rows.len() * 8 + self.entries.len() * record
    }

    /// Checks the structure: `pixels + 1` ascending offsets ending at the entry count, indices
    /// inside the cube and ascending within each row, finite values.
    pub fn check(&self, pixels: usize) -> Result<()> {
        let bad = |m: String| Err(Error::Invalid(format!("wavelet transport: {m}")));
        let s = self.settings;
        if !s.size.is_power_of_two() || s.size > crate::environment::MAX_CUBE_SIZE {
            return bad(format!(
                "cube size {} is not a power of two up to 128",
                s.size
            ));
        }
        if self.rows.len() != pixels + 1 || self.rows[0] != 0 {
            return bad(format!(
                "{} row offsets for {pixels} pixels",
                self.rows.len()
            ));
        }
        if *self.rows.last().expect("pixels + 1 offsets") != self.entries.len() as u64 {
            return bad("the row offsets do not end at the entry count".into());
        }
        let n = s.cube().texels() as u32;
        for p in 0..pixels {
            if self.rows[p + 1] < self.rows[p] {
                return bad(format!("row offsets fall at pixel {p}"));
            }
            let row = &self.entries[self.row(p)];
            if row.iter().any(|e| index(e) >= n)
                || row.windows(2).any(|w| index(&w[0]) >= index(&w[1]))
            {
                return bad(format!(
                    "pixel {p}: indices outside 0..{n} or not ascending"
                ));
            }
        }
        if let Some(v) = self
            .entries
            .iter()
            .flat_map(|e| &e[..3])
            .find(|v| !v.is_finite())
        {
            return bad(format!("a value is not finite ({v})"));
        }
        Ok(())
    }

    /// The transport cut again, to `threshold` and `kept` ([`select_largest`] on each stored row): what
    /// a render with those settings would have stored, when this one's cut was looser.
    pub fn cut(&self, threshold: f32, kept: usize) -> WaveletTransport {
        let pixels = self.rows.len() - 1;
        let mut out = WaveletTransport {
            settings: WaveletSettings {
                threshold,
                kept,
                ..self.settings
            },
            rows: Vec::with_capacity(pixels + 1),
            entries: Vec::new(),
        };
        out.rows.push(0);
        let mut order = Vec::new();
        for p in 0..pixels {
            // Keyed by position: a row's positions ascend with its indices.
            let row = self
                .row(p)
                .map(|k| (k as u32, [0, 1, 2].map(|c| self.entries[k][c] as f64)));
            select_largest(row, threshold, kept, &mut order);
            out.entries
                .extend(order.iter().map(|&(_, k)| self.entries[k as usize]));
            out.rows.push(out.entries.len() as u64);
        }
        out
    }

    /// The rows of `other` for the pixels where `take(p)`, this transport's elsewhere (the
    /// merge of a shard's tiles).
    pub fn merged(&self, other: &WaveletTransport, take: impl Fn(usize) -> bool) -> Self {
        let pixels = self.rows.len() - 1;
        let mut out = WaveletTransport {
            settings: self.settings,
            rows: Vec::with_capacity(pixels + 1),
            entries: Vec::new(),
        };
        out.rows.push(0);
        for p in 0..pixels {
            let from = if take(p) { other } else { self };
            out.entries.extend_from_slice(&from.entries[from.row(p)]);
            out.rows.push(out.entries.len() as u64);
        }
        out
    }

    /// The entries packed into 8 bytes for relighting in f16 (each value rounded once, by at
    /// most 2⁻¹¹ relative); an error if one overflows f16 or the cube has over 65536 texels.
    pub fn pack_f16(&self) -> Result<Vec<[u16; 4]>> {
        if self.settings.cube().texels() > 1 << 16 {
            return Err(Error::Invalid(format!(
                "a {0}×{0} cube has over 65536 texels: relight its wavelet transport in f32",
                self.settings.size
            )));
        }
        if let Some(v) = self
            .entries
            .iter()
            .flat_map(|e| &e[..3])
            .find(|v| v.abs() > f16::MAX.to_f32())
        {
            return Err(Error::Invalid(format!(
                "wavelet transport value {v} overflows f16 (max 65504): relight in f32"
            )));
        }
        Ok(self
            .entries
            .iter()
            .map(|e| {
                let h = [0, 1, 2].map(|c| f16::from_f32(e[c]).to_bits());
                [h[0], h[1], h[2], index(e) as u16]
            })
            .collect())
    }

    /// `out[p] += Σ_{k ∈ row p} value_k ⊙ light[index_k]` for every pixel (`out` interleaved
    /// RGB, `width` pixels per row; `light` the Haar coefficients, RGB and a 4th lane that is
    /// not read), image rows in parallel, from `entries` (this transport's own, or packed).
    /// Each pixel's sum is f32 `mul` then `add` in entry order (f16 values widened exactly,
    /// eight bytes read per entry, F16C on x86-64 where present, the same operations
    /// elsewhere), added to `out` once: scaling `light` by 2ᵏ scales it exactly, and its error
    /// against the exact sum is at most γ_n · Σ|v·l| for a row of n entries
    /// (γ_n = n·u/(1 − n·u), u = 2⁻²⁴). No allocation.
    pub fn add_into(&self, entries: Entries, light: &[[f32; 4]], width: usize, out: &mut [f32]) {
        let count = match entries {
            Entries::F32(e) => e.len(),
            Entries::F16(e) => e.len(),
        };
        assert_eq!(count, self.entries.len(), "one record per entry");
        assert_eq!(
            light.len(),
            self.settings.cube().texels(),
            "one light value per texel"
        );
        out.par_chunks_mut(3 * width)
            .enumerate()
            .for_each(|(y, out)| {
                for (x, o) in out.chunks_exact_mut(3).enumerate() {
                    let range = self.row(y * width + x);
                    if range.is_empty() {
                        continue;
                    }
                    let sum = match entries {
                        Entries::F32(e) => row_f32(&e[range], light),
                        Entries::F16(e) => row_f16(&e[range], light),
                    };
                    for c in 0..3 {
                        o[c] += sum[c];
                    }
                }
            });
    }
}

/// One row's sum from f32 records, in entry order.
#[inline]
fn row_f32(entries: &[[f32; 4]], light: &[[f32; 4]]) -> [f32; 3] {
    let mut sum = [0.0f32; 3];
    for e in entries {
        let l = light[index(e) as usize];
        for c in 0..3 {
            sum[c] += e[c] * l[c];
        }
    }
    sum
}

/// One row's sum from f16 records, in entry order: F16C (four halves widened by one
/// instruction) where the CPU has it, else the same products and sums after widening each
/// half (the same bits either way).
#[inline]
fn row_f16(entries: &[[u16; 4]], light: &[[f32; 4]]) -> [f32; 3] {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("f16c") {
            // SAFETY: the CPU has F16C (and so SSE2), checked just above.
            return unsafe { row_f16c(entries, light) };
        }
    }
    let mut sum = [0.0f32; 3];
    for e in entries {
        let l = light[e[3] as usize];
        for c in 0..3 {
            sum[c] += f16::from_bits(e[c]).to_f32() * l[c];
        }
    }
    sum
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "f16c")]
unsafe fn row_f16c(entries: &[[u16; 4]], light: &[[f32; 4]]) -> [f32; 3] {
    use std::arch::x86_64::*;
    let mut acc = _mm_setzero_ps();
    for e in entries {
        // The 4th half is the index's bits: widened and multiplied into a lane never read.
        let v = _mm_cvtph_ps(_mm_loadl_epi64(e.as_ptr() as *const __m128i));
        let l = _mm_loadu_ps(light[e[3] as usize].as_ptr());
        acc = _mm_add_ps(acc, _mm_mul_ps(v, l));
    }
    let mut lanes = [0.0f32; 4];
    _mm_storeu_ps(lanes.as_mut_ptr(), acc);
    [lanes[0], lanes[1], lanes[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row's records and the light vector it meets.
    type Row = (Vec<[f32; 4]>, Vec<[f32; 4]>);

    /// Rows of lengths 0 … 37 (every remainder mod 4) with mixed signs and magnitudes.
    fn rows() -> Vec<Row> {
        let mut x = 12345u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 8.0
        };
        let light: Vec<[f32; 4]> = (0..64).map(|_| [next(), next(), next(), 0.0]).collect();
        (0..38)
            .map(|n| {
                let entries = (0..n)
                    .map(|k| entry((k * 7 % 64) as u32, [next(), next(), next()]))
                    .collect();
                (entries, light.clone())
            })
            .collect()
    }

    /// The F16C path and the portable f16 path give the same bits; the f32 path is within
    /// γ_n · Σ|v·l| of the exact sum (f64 here, exact enough for products of f32).
    #[test]
    fn row_sums_agree_and_are_within_the_bound() {
        for (entries, light) in rows() {
            let exact: Vec<f64> = (0..3)
                .map(|c| {
                    entries
                        .iter()
                        .map(|e| e[c] as f64 * light[index(e) as usize][c] as f64)
                        .sum()
                })
                .collect();
            let magnitude: Vec<f64> = (0..3)
                .map(|c| {
                    entries
                        .iter()
                        .map(|e| (e[c] as f64 * light[index(e) as usize][c] as f64).abs())
                        .sum()
                })
                .collect();
            let n = entries.len() as f64;
            let u = 1.0 / 16_777_216.0;
            let sum = row_f32(&entries, &light);
            for c in 0..3 {
                assert!((sum[c] as f64 - exact[c]).abs() <= n * u / (1.0 - n * u) * magnitude[c]);
            }
            let half: Vec<[u16; 4]> = entries
                .iter()
                .map(|e| {
                    let h = [0, 1, 2].map(|c| f16::from_f32(e[c]).to_bits());
                    [h[0], h[1], h[2], index(e) as u16]
                })
                .collect();
            let mut portable = [0.0f32; 3];
            for e in &half {
                for c in 0..3 {
                    portable[c] += f16::from_bits(e[c]).to_f32() * light[e[3] as usize][c];
                }
            }
            assert_eq!(
                row_f16(&half, &light).map(f32::to_bits),
                portable.map(f32::to_bits)
            );
        }
    }
}
