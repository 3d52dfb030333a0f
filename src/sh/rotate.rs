//! Exact rotation of SH coefficients by the Ivanic–Ruedenberg recurrence.
//!
//! Rotating a function by R, `g(ω) = f(R⁻¹ω)`, maps each band's coefficients linearly:
//! `c'_l = D^l(R) c_l` with `D^l` the real `(2l+1)×(2l+1)` rotation matrix. Band 0 is `[1]`;
//! band 1 follows from `Y_1(ω) ∝ (y, z, x)` for m = −1, 0, 1: `D^1_mn = R_p(m) p(n)` with
//! `p(−1) = y, p(0) = z, p(1) = x`. Higher bands follow from the recurrence of J. Ivanic and
//! K. Ruedenberg, "Rotation Matrices for Real Spherical Harmonics. Direct Determination by
//! Recursion", J. Phys. Chem. 100, 6342–6347 (1996), with the corrections of their
//! "Additions and Corrections", J. Phys. Chem. A 102, 9099–9100 (1998):
//!
//! ```text
//! D^l_mn = u U + v V + w W,   denominator d = (l+n)(l−n), or 2l(2l−1) if |n| = l
//! u = √((l+m)(l−m)/d),  v = ½ √((1+δ_m0)(l+|m|−1)(l+|m|)/d) (1−2δ_m0),
//! w = −½ √((l−|m|−1)(l−|m|)/d) (1−δ_m0)
//! P(i, a, n) = D^1_i1 D^(l−1)_a,l−1 − D^1_i,−1 D^(l−1)_a,−l+1   if n = l
//!            = D^1_i1 D^(l−1)_a,−l+1 + D^1_i,−1 D^(l−1)_a,l−1   if n = −l
//!            = D^1_i0 D^(l−1)_a,n                               otherwise
//! U = P(0, m, n)
//! V = P(1, 1, n) + P(−1, −1, n)                                 m = 0
//!   = P(1, m−1, n) √(1+δ_m1) − P(−1, −m+1, n) (1−δ_m1)          m > 0
//!   = P(1, m+1, n) (1−δ_m,−1) + P(−1, −m−1, n) √(1+δ_m,−1)      m < 0
//! W = P(1, m+1, n) + P(−1, −m−1, n)                             m > 0
//!   = P(1, m−1, n) − P(−1, −m+1, n)                             m < 0
//! ```
//!
//! The recurrence holds for this convention (no Condon–Shortley phase) as written: flipping
//! the sign of every odd-m function multiplies both sides by the same `(−1)^(m+n)`. It runs in
//! f64 after the input matrix is made exactly orthogonal (polar decomposition), so each `D^l`
//! is orthogonal to f64 rounding. Building costs O(L³); applying, O(L³) per colour.

use glam::{DMat3, DVec3, Mat3, Quat, Vec3};

#[cfg(test)]
use super::coefficient_count;

/// The rotation matrices `D^0 … D^L` of one 3D rotation, built once, applied to any number of
/// coefficient vectors of order ≤ L.
///
/// Semantics: if `c` are the coefficients of the environment radiance `f(ω)`, the rotated
/// coefficients are those of `g(ω) = f(R⁻¹ω)`: the lighting turns by R, light arriving from `d`
/// arrives from `R d` (the scene format's `rotation = { axis, degrees }`, with
/// [`rotation_from_axis_angle`]). Rotating coefficients equals projecting the rotated map.
///
/// ```
/// use relight::sh::{index, rotation_from_axis_angle, ShRotation};
/// use glam::Vec3;
/// // Light from +x (the l = 1 function 0.488603 x), turned 90° about +y, comes from −z.
/// let rotation = ShRotation::new(rotation_from_axis_angle(Vec3::Y, 90.0), 1);
/// let mut c = vec![Vec3::ZERO; 4];
/// c[index(1, 1)] = Vec3::ONE;
/// let turned = rotation.apply(&c);
/// assert!((turned[index(1, 0)] + Vec3::ONE).abs().max_element() < 1e-6);
/// ```
#[derive(Clone, Debug)]
pub struct ShRotation {
    bands: Vec<Band>,
}

/// One band's matrix, row-major, rows m (output) and columns n (input) both from −l to l.
#[derive(Clone, Debug)]
struct Band {
    l: i32,
    data: Vec<f64>,
}

impl Band {
    #[inline]
    fn at(&self, m: i32, n: i32) -> f64 {
        self.data[((m + self.l) * (2 * self.l + 1) + n + self.l) as usize]
    }
}

impl ShRotation {
    /// The band matrices of `rotation` for bands `0..=order`. `rotation` must be a proper
    /// rotation (orthonormal, determinant +1, up to f32 rounding); it is re-orthonormalised in f64.
    ///
    /// # Panics
    /// In debug builds, if `rotation` is far from a proper rotation.
    #[must_use]
    pub fn new(rotation: Mat3, order: usize) -> Self {
        let r = nearest_rotation(rotation.as_dmat3());
        let mut bands = vec![Band {
            l: 0,
            data: vec![1.0],
        }];
        if order >= 1 {
            let p = [1, 2, 0]; // m = −1, 0, 1 ↔ y, z, x
            let data = (0..9).map(|k| r.col(p[k % 3])[p[k / 3]]).collect();
            bands.push(Band { l: 1, data });
        }
        for l in 2..=order as i32 {
            let band = next_band(&bands[1], &bands[l as usize - 1], l);
            bands.push(band);
        }
        ShRotation { bands }
    }

    /// [`ShRotation::new`] from a unit quaternion.
    #[must_use]
    pub fn from_quat(rotation: Quat, order: usize) -> Self {
        Self::new(Mat3::from_quat(rotation), order)
    }

    /// The highest band this rotation covers.
    #[must_use]
    pub fn order(&self) -> usize {
        self.bands.len() - 1
    }

    /// `D^l`, row-major `(2l+1)²`, rows and columns m = −l..=l: `c'_(l,m) = Σ_n D_mn c_(l,n)`.
    ///
    /// # Panics
    /// If `l > self.order()`.
    #[must_use]
    pub fn band(&self, l: usize) -> &[f64] {
        &self.bands[l].data
    }

    /// Rotated copies of `coefficients` (any whole number of bands up to `self.order()`).
    ///
    /// # Panics
    /// If `coefficients.len()` is not `(L + 1)²` with `L ≤ self.order()`.
    #[must_use]
    pub fn apply(&self, coefficients: &[Vec3]) -> Vec<Vec3> {
        let mut out = vec![Vec3::ZERO; coefficients.len()];
        self.apply_into(coefficients, &mut out);
        out
    }

    /// Writes the rotated `coefficients` into `out` (same length); no allocation.
    ///
    /// # Panics
    /// If the lengths differ or are not `(L + 1)²` with `L ≤ self.order()`.
    pub fn apply_into(&self, coefficients: &[Vec3], out: &mut [Vec3]) {
        assert_eq!(
            coefficients.len(),
            out.len(),
            "input and output coefficient counts differ"
        );
        for l in 0..self.bands_of(coefficients.len()) {
            let range = l * l..(l + 1) * (l + 1);
            rotate_band(
                &self.bands[l],
                &coefficients[range.clone()],
                &mut out[range],
            );
        }
    }

    /// Rotates `coefficients` in place (one scratch allocation of `2L + 1` per call).
    ///
    /// # Panics
    /// If `coefficients.len()` is not `(L + 1)²` with `L ≤ self.order()`.
    pub fn apply_in_place(&self, coefficients: &mut [Vec3]) {
        let bands = self.bands_of(coefficients.len());
        let mut scratch = vec![Vec3::ZERO; 2 * bands.max(1) - 1];
        for l in 0..bands {
            let range = l * l..(l + 1) * (l + 1);
            let band_out = &mut scratch[..2 * l + 1];
            rotate_band(&self.bands[l], &coefficients[range.clone()], band_out);
            coefficients[range].copy_from_slice(band_out);
        }
    }

    /// The number of bands in `count` coefficients, checked against this rotation.
    fn bands_of(&self, count: usize) -> usize {
        match super::order_of_count(count) {
            Some(order) if order <= self.order() => order + 1,
            None if count == 0 => 0,
            _ => panic!(
                "{count} coefficients are not (L+1)² with L ≤ {}",
                self.order()
            ),
        }
    }
}

/// The right-handed rotation by `degrees` about `axis` (need not be unit length): light
/// arriving from +x, rotated 90° about +y, arrives from −z. Whole turns are reduced exactly
/// (in f64, modulo 360°) before the sine and cosine, so 360° gives the identity exactly.
///
/// ```
/// use relight::sh::rotation_from_axis_angle;
/// use glam::Vec3;
/// let r = rotation_from_axis_angle(Vec3::Y, 90.0);
/// assert!((r * Vec3::X + Vec3::Z).length() < 1e-6);
/// assert_eq!(rotation_from_axis_angle(Vec3::new(1.0, 2.0, 3.0), 360.0), glam::Mat3::IDENTITY);
/// ```
///
/// # Panics
/// If `axis` has zero length or is not finite (the scene loader rejects such axes).
#[must_use]
pub fn rotation_from_axis_angle(axis: Vec3, degrees: f32) -> Mat3 {
    let axis = axis.as_dvec3();
    assert!(
        axis.is_finite() && axis.length() > 0.0,
        "rotation axis {axis} has no direction"
    );
    let radians = (degrees as f64).rem_euclid(360.0).to_radians();
    DMat3::from_axis_angle(axis.normalize(), radians).as_mat3()
}

/// The rotation `R_y(yaw) · R_x(pitch) · R_z(roll)` (degrees, each right-handed about its world
/// axis; +y is up): roll about the view axis first, then pitch about +x, then yaw about +y.
/// Composed in f64 and rounded once.
#[must_use]
pub fn rotation_from_yaw_pitch_roll(yaw: f32, pitch: f32, roll: f32) -> Mat3 {
    let turn = |axis: DVec3, degrees: f32| {
        DMat3::from_axis_angle(axis, (degrees as f64).rem_euclid(360.0).to_radians())
    };
    (turn(DVec3::Y, yaw) * turn(DVec3::X, pitch) * turn(DVec3::Z, roll)).as_mat3()
}

/// The yaw, pitch and roll (degrees; pitch in [−90, 90], yaw and roll in (−180, 180]) of a
/// rotation, so that [`rotation_from_yaw_pitch_roll`] gives it back up to f32 rounding. At
/// pitch ±90° (gimbal lock) the roll is taken as zero.
#[must_use]
pub fn yaw_pitch_roll(rotation: Mat3) -> [f32; 3] {
    let m = rotation.as_dmat3();
    // m.col(c)[r] is row r, column c. For R_y(a) R_x(b) R_z(c): m12 = −sin b,
    // (m02, m22) = cos b (sin a, cos a), (m10, m11) = cos b (sin c, cos c).
    let pitch = (-m.col(2)[1]).clamp(-1.0, 1.0).asin();
    let (yaw, roll) = if pitch.cos() > 1e-6 {
        (
            m.col(2)[0].atan2(m.col(2)[2]),
            m.col(0)[1].atan2(m.col(1)[1]),
        )
    } else {
        // R_y(a) R_x(±90°): (m00, m20) = (cos a, −sin a).
        ((-m.col(0)[2]).atan2(m.col(0)[0]), 0.0)
    };
    [yaw, pitch, roll].map(|r| r.to_degrees() as f32)
}

/// The orthogonal polar factor of `m` (Newton's iteration `M ← (M + M⁻ᵀ)/2`, quadratically
/// convergent): the rotation nearest to a rotation matrix rounded to f32.
fn nearest_rotation(m: DMat3) -> DMat3 {
    debug_assert!(
        (m.transpose() * m - DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .all(|e| e.abs() < 1e-3)
            && m.determinant() > 0.0,
        "not a proper rotation: {m}"
    );
    let mut r = m;
    for _ in 0..8 {
        let next = (r + r.inverse().transpose()) * 0.5;
        let change = (next - r)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, e| a.max(e.abs()));
        r = next;
        if change < 1e-16 {
            break;
        }
    }
    r
}

/// `c' = D c` for one band, accumulated in f64.
fn rotate_band(d: &Band, input: &[Vec3], out: &mut [Vec3]) {
    let size = input.len();
    for (row, o) in out.iter_mut().enumerate() {
        let coefficients = &d.data[row * size..(row + 1) * size];
        let sum: DVec3 = coefficients
            .iter()
            .zip(input)
            .map(|(w, c)| c.as_dvec3() * *w)
            .sum();
        *o = sum.as_vec3();
    }
}

/// `D^l` from `D^1` and `D^(l−1)` (module docs).
fn next_band(r1: &Band, previous: &Band, l: i32) -> Band {
    let size = 2 * l + 1;
    let mut data = vec![0.0; (size * size) as usize];
    let p = |i: i32, a: i32, n: i32| -> f64 {
        if n == l {
            r1.at(i, 1) * previous.at(a, l - 1) - r1.at(i, -1) * previous.at(a, -l + 1)
        } else if n == -l {
            r1.at(i, 1) * previous.at(a, -l + 1) + r1.at(i, -1) * previous.at(a, l - 1)
        } else {
            r1.at(i, 0) * previous.at(a, n)
        }
    };
    for m in -l..=l {
        for n in -l..=l {
            let (ma, delta0) = (m.abs(), f64::from(u8::from(m == 0)));
            let denominator = if n.abs() == l {
                (2 * l * (2 * l - 1)) as f64
            } else {
                ((l + n) * (l - n)) as f64
            };
            let mut value = 0.0;
            if ma < l {
                value += (((l + m) * (l - m)) as f64 / denominator).sqrt() * p(0, m, n);
            }
            let v = 0.5
                * ((1.0 + delta0) * ((l + ma - 1) * (l + ma)) as f64 / denominator).sqrt()
                * (1.0 - 2.0 * delta0);
            value += v * match m {
                0 => p(1, 1, n) + p(-1, -1, n),
                1 => p(1, 0, n) * std::f64::consts::SQRT_2,
                -1 => p(-1, 0, n) * std::f64::consts::SQRT_2,
                m if m > 0 => p(1, m - 1, n) - p(-1, -m + 1, n),
                m => p(1, m + 1, n) + p(-1, -m - 1, n),
            };
            if m != 0 && ma < l - 1 {
                let w = -0.5 * (((l - ma - 1) * (l - ma)) as f64 / denominator).sqrt();
                value += w * if m > 0 {
                    p(1, m + 1, n) + p(-1, -m - 1, n)
                } else {
                    p(1, m - 1, n) - p(-1, -m + 1, n)
                };
            }
            data[((m + l) * size + n + l) as usize] = value;
        }
    }
    Band { l, data }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_band_matrix_of_order_30_is_orthogonal() {
        // Built in f64 from an exactly orthogonal R; the recurrence adds a few roundings per
        // band, so DᵀD = I to ~30 · 1e-16 · (2l + 1); 1e-11 leaves two orders of margin.
        let axis = Vec3::new(0.3, -0.7, 0.2);
        let rotation = ShRotation::new(rotation_from_axis_angle(axis, 73.0), 30);
        for (l, band) in rotation.bands.iter().enumerate() {
            let size = 2 * l + 1;
            for i in 0..size {
                for j in 0..size {
                    let dot: f64 = (0..size)
                        .map(|k| band.data[k * size + i] * band.data[k * size + j])
                        .sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((dot - want).abs() < 1e-11, "band {l}: (DᵀD)_{i}{j} = {dot}");
                }
            }
        }
        assert_eq!(coefficient_count(rotation.order()), 961);
    }
}
