//! Linear maps between RGB channels, for light that changes colour (fluorescence).
//!
//! Every 3×3 matrix `T` (output channel c from input channel i) splits into three diagonals by
//! how far it moves light: `T = Σ_s diag(t_s) · P_s`, where `(P_s x)[c] = x[(c + s) mod 3]`.
//! [`ChannelMap`] stores `t_0, t_1, t_2`: `t_0` is the ordinary per-channel throughput and
//! `t_1`, `t_2` are zero unless a fluorescent surface is on the way. The split is the basis's
//! own: term image `s` of a light (`cross<s>.<layer>`, s = 1, 2) holds `t_s`, and its weight in
//! channel c is the light's colour in channel (c + s) mod 3 ([`shift_channels`]), so the
//! relight kernel keeps its per-channel weights.
//!
//! Products compose shifts: `diag(u)·P_a · diag(v)·P_b = diag(u ⊙ shift(v, a))·P_(a+b)`.

use glam::Vec3;
use std::ops::Mul;

/// `v` with its channels moved by `s`: channel c of the result is channel (c + s) mod 3 of `v`.
#[inline]
pub fn shift_channels(v: Vec3, s: usize) -> Vec3 {
    match s % 3 {
        0 => v,
        1 => Vec3::new(v.y, v.z, v.x),
        _ => Vec3::new(v.z, v.x, v.y),
    }
}

/// A 3×3 map from input to output channels, split by shift (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelMap {
    /// `shifts[s][c]`: what output channel c gets per unit of input channel (c + s) mod 3.
    pub shifts: [Vec3; 3],
}

impl ChannelMap {
    pub const ZERO: ChannelMap = ChannelMap {
        shifts: [Vec3::ZERO; 3],
    };
    pub const IDENTITY: ChannelMap = ChannelMap::diagonal(Vec3::ONE);

    /// The channel-preserving map `diag(v)`.
    #[inline]
    pub const fn diagonal(v: Vec3) -> ChannelMap {
        ChannelMap {
            shifts: [v, Vec3::ZERO, Vec3::ZERO],
        }
    }

    /// Whether the map keeps every channel to itself.
    #[inline]
    pub fn is_diagonal(&self) -> bool {
        self.shifts[1] == Vec3::ZERO && self.shifts[2] == Vec3::ZERO
    }

    /// The matrix entry `T[output][input]`.
    pub fn entry(&self, output: usize, input: usize) -> f32 {
        self.shifts[(input + 3 - output) % 3][output]
    }

    /// The map of the matrix `m[output][input]`.
    pub fn from_matrix(m: [[f32; 3]; 3]) -> ChannelMap {
        let mut shifts = [Vec3::ZERO; 3];
        for (s, shift) in shifts.iter_mut().enumerate() {
            for c in 0..3 {
                shift[c] = m[c][(c + s) % 3];
            }
        }
        ChannelMap { shifts }
    }

    /// `self · diag(v)`: scales each input channel (the common case, a diagonal step, costs
    /// three products and leaves an all-diagonal map's bits as `t_0 ⊙ v` alone would).
    #[inline]
    pub fn scaled(&self, v: Vec3) -> ChannelMap {
        ChannelMap {
            shifts: [
                self.shifts[0] * v,
                self.shifts[1] * shift_channels(v, 1),
                self.shifts[2] * shift_channels(v, 2),
            ],
        }
    }

    /// Shift `s` of the product `self · other`.
    #[inline]
    pub fn product_shift(&self, other: &ChannelMap, s: usize) -> Vec3 {
        let mut t = self.shifts[0] * other.shifts[s];
        for a in 1..3 {
            t += self.shifts[a] * shift_channels(other.shifts[(s + 3 - a) % 3], a);
        }
        t
    }

    /// The map applied to the RGB vector `x`: `Σ_s t_s ⊙ shift(x, s)`.
    #[inline]
    pub fn apply(&self, x: Vec3) -> Vec3 {
        self.shifts[0] * x
            + self.shifts[1] * shift_channels(x, 1)
            + self.shifts[2] * shift_channels(x, 2)
    }
}

impl Mul for ChannelMap {
    type Output = ChannelMap;
    /// The product: `self` after `rhs` (light goes through `rhs` first).
    #[inline]
    fn mul(self, rhs: ChannelMap) -> ChannelMap {
        ChannelMap {
            shifts: [0, 1, 2].map(|s| self.product_shift(&rhs, s)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(t: &ChannelMap) -> [[f32; 3]; 3] {
        let mut m = [[0.0; 3]; 3];
        for (o, row) in m.iter_mut().enumerate() {
            for (i, v) in row.iter_mut().enumerate() {
                *v = t.entry(o, i);
            }
        }
        m
    }

    fn dense_product(a: [[f32; 3]; 3], b: [[f32; 3]; 3]) -> [[f32; 3]; 3] {
        let mut m = [[0.0; 3]; 3];
        for (o, row) in m.iter_mut().enumerate() {
            for (i, v) in row.iter_mut().enumerate() {
                *v = (0..3).map(|j| a[o][j] * b[j][i]).sum();
            }
        }
        m
    }

    /// Small integers, so that every product and sum below is exact in f32 and the split
    /// must agree with the dense 3×3 arithmetic bit for bit.
    const A: [[f32; 3]; 3] = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]];
    const B: [[f32; 3]; 3] = [[2.0, 0.0, 1.0], [3.0, 1.0, 0.0], [0.0, 5.0, 4.0]];

    #[test]
    fn split_round_trips_and_multiplies_as_matrices() {
        let (a, b) = (ChannelMap::from_matrix(A), ChannelMap::from_matrix(B));
        assert_eq!(matrix(&a), A);
        assert_eq!(matrix(&(a * b)), dense_product(A, B));
        assert_eq!(matrix(&(b * a)), dense_product(B, A));
        let x = Vec3::new(1.0, 10.0, 100.0);
        let dense: Vec<f32> = (0..3)
            .map(|o| (0..3).map(|i| A[o][i] * x[i]).sum())
            .collect();
        assert_eq!(a.apply(x).to_array().to_vec(), dense);
        let d = Vec3::new(2.0, 3.0, 5.0);
        assert_eq!(a.scaled(d), a * ChannelMap::diagonal(d));
    }

    #[test]
    fn shifts_read_the_channel_they_name() {
        let v = Vec3::new(1.0, 2.0, 3.0);
        assert_eq!(shift_channels(v, 0), v);
        assert_eq!(shift_channels(v, 1), Vec3::new(2.0, 3.0, 1.0));
        assert_eq!(shift_channels(v, 2), Vec3::new(3.0, 1.0, 2.0));
        // Entry (output g, input b) of a map is in shift 1 at channel g.
        let mut t = ChannelMap::ZERO;
        t.shifts[1].y = 7.0;
        assert_eq!(t.entry(1, 2), 7.0);
        assert!(!t.is_diagonal() && ChannelMap::diagonal(v).is_diagonal());
    }
}
