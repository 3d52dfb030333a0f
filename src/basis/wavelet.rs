//! The wavelet environment transport of a basis (`[environment] basis = "wavelet"`): for each
//! pixel a sparse row over the Haar coefficients of a cube map of 6N² texels, the row of the
//! transport `∫_texel f cosθ V dω` (with the path's prefix) transformed per face
//! (`environment/haar.rs`) and cut to its largest coefficients. The relit pixel is the row's dot
//! product with the lighting's own Haar coefficients ([`crate::lighting::CubeLight`]): a sparse
//! matrix times a dense vector, linear in the lighting.

use crate::environment::WaveletSettings;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// The cut of one row: `order` holds its nonzero coefficients as (energy, index); what stays
/// is the `kept` largest by energy (ties by index), less the smallest of them while everything
/// left out holds at most `threshold²` of the row's energy, in ascending index order. So the
/// relit error of the row is at most `threshold · |row| · |light|` (Cauchy–Schwarz), or what
/// the cap `kept` leaves out.
pub fn select(order: &mut Vec<(f64, u32)>, threshold: f32, kept: usize) {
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
/// coefficient index (`< 6N²`, ascending within a row) and its RGB value.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveletTransport {
    pub settings: WaveletSettings,
    pub rows: Vec<u64>,
    pub indices: Vec<u32>,
    pub values: Vec<[f32; 3]>,
}

/// A stored value type the sparse relight reads: f32, or f16 widened exactly.
pub trait SparseValue: Copy + Send + Sync {
    fn widen(self) -> f32;
}

impl SparseValue for f32 {
    #[inline]
    fn widen(self) -> f32 {
        self
    }
}

impl SparseValue for half::f16 {
    #[inline]
    fn widen(self) -> f32 {
        self.to_f32()
    }
}

impl WaveletTransport {
    /// The entries of pixel `p`.
    #[inline]
    pub fn row(&self, p: usize) -> std::ops::Range<usize> {
        self.rows[p] as usize..self.rows[p + 1] as usize
    }

    /// The number of stored coefficients.
    pub fn entries(&self) -> usize {
        self.indices.len()
    }

    /// Bytes held in memory: 8 per row offset, 4 per index, 12 per RGB value.
    pub fn bytes(&self) -> usize {
        self.rows.len() * 8 + self.indices.len() * 16
    }

    /// Checks the structure: `pixels + 1` ascending offsets ending at the entry count, indices
    /// inside the cube and ascending within each row, finite values.
    pub fn check(&self, pixels: usize) -> Result<()> {
        let bad = |m: String| Err(Error::Invalid(format!("wavelet transport: {m}")));
        let s = self.settings;
        if !s.size.is_power_of_two() || s.size > crate::environment::MAX_CUBE_SIZE {
            return bad(format!("cube size {} is not a power of two up to 128", s.size));
        }
        if self.rows.len() != pixels + 1 || self.rows[0] != 0 {
            return bad(format!("{} row offsets for {pixels} pixels", self.rows.len()));
        }
        if self.indices.len() != self.values.len()
            || *self.rows.last().expect("pixels + 1 offsets") != self.indices.len() as u64
        {
            return bad("the row offsets do not end at the entry count".into());
        }
        let n = s.cube().texels() as u32;
        for p in 0..pixels {
            if self.rows[p + 1] < self.rows[p] {
                return bad(format!("row offsets fall at pixel {p}"));
            }
            let row = &self.indices[self.row(p)];
            if row.iter().any(|&i| i >= n) || row.windows(2).any(|w| w[0] >= w[1]) {
                return bad(format!("pixel {p}: indices outside 0..{n} or not ascending"));
            }
        }
        if let Some(v) = self.values.iter().flatten().find(|v| !v.is_finite()) {
            return bad(format!("a value is not finite ({v})"));
        }
        Ok(())
    }

    /// The transport cut again, to `threshold` and `kept` ([`select`] on each stored row): what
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
            indices: Vec::new(),
            values: Vec::new(),
        };
        out.rows.push(0);
        let mut order = Vec::new();
        for p in 0..pixels {
            let range = self.row(p);
            order.clear();
            for k in range {
                let v = self.values[k].map(|c| c as f64);
                let e = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                if e > 0.0 {
                    order.push((e, k as u32));
                }
            }
            select(&mut order, threshold, kept);
            for &(_, k) in order.iter() {
                out.indices.push(self.indices[k as usize]);
                out.values.push(self.values[k as usize]);
            }
            out.rows.push(out.indices.len() as u64);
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
            indices: Vec::new(),
            values: Vec::new(),
        };
        out.rows.push(0);
        for p in 0..pixels {
            let from = if take(p) { other } else { self };
            let range = from.row(p);
            out.indices.extend_from_slice(&from.indices[range.clone()]);
            out.values.extend_from_slice(&from.values[range]);
            out.rows.push(out.indices.len() as u64);
        }
        out
    }

    /// `out[p] += Σ_{k ∈ row p} values[k] ⊙ light[indices[k]]` for every pixel (`out`
    /// interleaved RGB, `width` pixels per row), rows of the image in parallel. Each pixel's
    /// sum is f32 `mul` then `add` in index order, added to `out` once: scaling `light` by 2ᵏ
    /// scales it exactly, and its error against the exact sum is at most γ_n · Σ|v·l| for a
    /// row of n entries (γ_n = n·u/(1 − n·u), u = 2⁻²⁴). No allocation.
    pub fn add_into<V: SparseValue>(
        &self,
        values: &[[V; 3]],
        light: &[[f32; 3]],
        width: usize,
        out: &mut [f32],
    ) {
        assert_eq!(values.len(), self.indices.len(), "one value per entry");
        out.par_chunks_mut(3 * width)
            .enumerate()
            .for_each(|(y, out)| {
                for (x, o) in out.chunks_exact_mut(3).enumerate() {
                    let range = self.row(y * width + x);
                    if range.is_empty() {
                        continue;
                    }
                    let mut sum = [0.0f32; 3];
                    for (&i, v) in self.indices[range.clone()].iter().zip(&values[range]) {
                        let l = light[i as usize];
                        for c in 0..3 {
                            sum[c] += v[c].widen() * l[c];
                        }
                    }
                    for c in 0..3 {
                        o[c] += sum[c];
                    }
                }
            });
    }
}
