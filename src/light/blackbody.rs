//! Blackbody colours: a light's colour given as a temperature in kelvin (as USD's
//! `colorTemperature`), the chromaticity of Planck's radiator, in linear Rec.709 RGB normalised
//! to unit luminance, so that a temperature changes a light's colour and never its brightness.
//!
//! The spectrum B(λ, T) = λ⁻⁵ / (exp(c₂ / λT) − 1) is integrated against the CIE 1931 2°
//! colour-matching functions at 5 nm, 360–830 nm (the standard's table, printed by
//! `tools/cie_1931_table.py`), giving XYZ, scaled to Y = 1 and taken to linear Rec.709 by the
//! standard matrix. Below about 1900 K the colour lies outside the Rec.709 gamut (blue < 0):
//! negative components are set to zero and the luminance made 1 again, so every colour is a
//! valid, non-negative light colour. Only the ratios matter, so constants cancel.

use glam::{DVec3, Vec3};

/// The temperatures accepted, in kelvin: candle flame to blue sky.
pub const KELVIN_RANGE: (f64, f64) = (1000.0, 40000.0);

/// Luminance of linear Rec.709 RGB: the Y row of the RGB → XYZ matrix (the inverse of
/// `XYZ_TO_RGB` below).
pub const LUMINANCE_709: DVec3 = DVec3::new(0.212_672_9, 0.715_152_2, 0.072_175_0);

/// XYZ → linear Rec.709 (sRGB primaries, D65 white), by rows.
const XYZ_TO_RGB: [[f64; 3]; 3] = [
    [3.240_454_2, -1.537_138_5, -0.498_531_4],
    [-0.969_266_0, 1.876_010_8, 0.041_556_0],
    [0.055_643_4, -0.204_025_9, 1.057_225_2],
];

/// Planck's second radiation constant c₂ = hc/k, in m·K.
const C2: f64 = 1.438_776_877e-2;

/// CIE 1931 2° x̄, ȳ, z̄ at 360, 365, …, 830 nm (95 rows).
#[rustfmt::skip]
const CMF: [[f64; 3]; 95] = [
    [1.299000e-04, 3.917000e-06, 6.061000e-04],
    [2.321000e-04, 6.965000e-06, 1.086000e-03],
    [4.149000e-04, 1.239000e-05, 1.946000e-03],
    [7.416000e-04, 2.202000e-05, 3.486000e-03],
    [1.368000e-03, 3.900000e-05, 6.450001e-03],
    [2.236000e-03, 6.400000e-05, 1.054999e-02],
    [4.243000e-03, 1.200000e-04, 2.005001e-02],
    [7.650000e-03, 2.170000e-04, 3.621000e-02],
    [1.431000e-02, 3.960000e-04, 6.785001e-02],
    [2.319000e-02, 6.400000e-04, 1.102000e-01],
    [4.351000e-02, 1.210000e-03, 2.074000e-01],
    [7.763000e-02, 2.180000e-03, 3.713000e-01],
    [1.343800e-01, 4.000000e-03, 6.456000e-01],
    [2.147700e-01, 7.300000e-03, 1.039050e+00],
    [2.839000e-01, 1.160000e-02, 1.385600e+00],
    [3.285000e-01, 1.684000e-02, 1.622960e+00],
    [3.482800e-01, 2.300000e-02, 1.747060e+00],
    [3.480600e-01, 2.980000e-02, 1.782600e+00],
    [3.362000e-01, 3.800000e-02, 1.772110e+00],
    [3.187000e-01, 4.800000e-02, 1.744100e+00],
    [2.908000e-01, 6.000000e-02, 1.669200e+00],
    [2.511000e-01, 7.390000e-02, 1.528100e+00],
    [1.953600e-01, 9.098000e-02, 1.287640e+00],
    [1.421000e-01, 1.126000e-01, 1.041900e+00],
    [9.564000e-02, 1.390200e-01, 8.129501e-01],
    [5.795001e-02, 1.693000e-01, 6.162000e-01],
    [3.201000e-02, 2.080200e-01, 4.651800e-01],
    [1.470000e-02, 2.586000e-01, 3.533000e-01],
    [4.900000e-03, 3.230000e-01, 2.720000e-01],
    [2.400000e-03, 4.073000e-01, 2.123000e-01],
    [9.300000e-03, 5.030000e-01, 1.582000e-01],
    [2.910000e-02, 6.082000e-01, 1.117000e-01],
    [6.327000e-02, 7.100000e-01, 7.824999e-02],
    [1.096000e-01, 7.932000e-01, 5.725001e-02],
    [1.655000e-01, 8.620000e-01, 4.216000e-02],
    [2.257499e-01, 9.148501e-01, 2.984000e-02],
    [2.904000e-01, 9.540000e-01, 2.030000e-02],
    [3.597000e-01, 9.803000e-01, 1.340000e-02],
    [4.334499e-01, 9.949501e-01, 8.749999e-03],
    [5.120501e-01, 1.000000e+00, 5.749999e-03],
    [5.945000e-01, 9.950000e-01, 3.900000e-03],
    [6.784000e-01, 9.786000e-01, 2.749999e-03],
    [7.621000e-01, 9.520000e-01, 2.100000e-03],
    [8.425000e-01, 9.154000e-01, 1.800000e-03],
    [9.163000e-01, 8.700000e-01, 1.650001e-03],
    [9.786000e-01, 8.163000e-01, 1.400000e-03],
    [1.026300e+00, 7.570000e-01, 1.100000e-03],
    [1.056700e+00, 6.949000e-01, 1.000000e-03],
    [1.062200e+00, 6.310000e-01, 8.000000e-04],
    [1.045600e+00, 5.668000e-01, 6.000000e-04],
    [1.002600e+00, 5.030000e-01, 3.400000e-04],
    [9.384000e-01, 4.412000e-01, 2.400000e-04],
    [8.544499e-01, 3.810000e-01, 1.900000e-04],
    [7.514000e-01, 3.210000e-01, 1.000000e-04],
    [6.424000e-01, 2.650000e-01, 4.999999e-05],
    [5.419000e-01, 2.170000e-01, 3.000000e-05],
    [4.479000e-01, 1.750000e-01, 2.000000e-05],
    [3.608000e-01, 1.382000e-01, 1.000000e-05],
    [2.835000e-01, 1.070000e-01, -1.905824e-21],
    [2.187000e-01, 8.160000e-02, 0.000000e+00],
    [1.649000e-01, 6.100000e-02, 0.000000e+00],
    [1.212000e-01, 4.458000e-02, 0.000000e+00],
    [8.740000e-02, 3.200000e-02, 0.000000e+00],
    [6.360000e-02, 2.320000e-02, 0.000000e+00],
    [4.677000e-02, 1.700000e-02, 0.000000e+00],
    [3.290000e-02, 1.192000e-02, 0.000000e+00],
    [2.270000e-02, 8.210000e-03, 0.000000e+00],
    [1.584000e-02, 5.723000e-03, 0.000000e+00],
    [1.135916e-02, 4.102000e-03, 0.000000e+00],
    [8.110916e-03, 2.929000e-03, 0.000000e+00],
    [5.790346e-03, 2.091000e-03, 0.000000e+00],
    [4.109457e-03, 1.484000e-03, 0.000000e+00],
    [2.899327e-03, 1.047000e-03, 0.000000e+00],
    [2.049190e-03, 7.400000e-04, 0.000000e+00],
    [1.439971e-03, 5.200000e-04, 0.000000e+00],
    [9.999493e-04, 3.611000e-04, 0.000000e+00],
    [6.900786e-04, 2.492000e-04, 0.000000e+00],
    [4.760213e-04, 1.719000e-04, 0.000000e+00],
    [3.323011e-04, 1.200000e-04, 0.000000e+00],
    [2.348261e-04, 8.480000e-05, 0.000000e+00],
    [1.661505e-04, 6.000000e-05, 0.000000e+00],
    [1.174130e-04, 4.240000e-05, 0.000000e+00],
    [8.307527e-05, 3.000000e-05, 0.000000e+00],
    [5.870652e-05, 2.120000e-05, 0.000000e+00],
    [4.150994e-05, 1.499000e-05, 0.000000e+00],
    [2.935326e-05, 1.060000e-05, 0.000000e+00],
    [2.067383e-05, 7.465700e-06, 0.000000e+00],
    [1.455977e-05, 5.257800e-06, 0.000000e+00],
    [1.025398e-05, 3.702900e-06, 0.000000e+00],
    [7.221456e-06, 2.607800e-06, 0.000000e+00],
    [5.085868e-06, 1.836600e-06, 0.000000e+00],
    [3.581652e-06, 1.293400e-06, 0.000000e+00],
    [2.522525e-06, 9.109300e-07, 0.000000e+00],
    [1.776509e-06, 6.415300e-07, 0.000000e+00],
    [1.251141e-06, 4.518100e-07, 0.000000e+00],
];

/// The blackbody's tristimulus values (unscaled) at `kelvin`.
pub fn blackbody_xyz(kelvin: f64) -> DVec3 {
    CMF.iter().enumerate().fold(DVec3::ZERO, |sum, (i, cmf)| {
        let metres = (360.0 + 5.0 * i as f64) * 1e-9;
        // exp_m1 keeps the ratio accurate where c₂/λT is small (hot, red end).
        let planck = 1.0 / (metres.powi(5) * (C2 / (metres * kelvin)).exp_m1());
        sum + DVec3::from_array(*cmf) * planck
    })
}

/// The colour of a blackbody at `kelvin` (within [`KELVIN_RANGE`]) in linear Rec.709 RGB, with
/// unit luminance and no negative component.
pub fn blackbody_rgb(kelvin: f64) -> Vec3 {
    let xyz = blackbody_xyz(kelvin);
    let xyz = xyz / xyz.y;
    let rgb =
        DVec3::from_array(XYZ_TO_RGB.map(|row| DVec3::from_array(row).dot(xyz))).max(DVec3::ZERO);
    (rgb / rgb.dot(LUMINANCE_709)).as_vec3()
}

/// Checks a temperature: finite and within [`KELVIN_RANGE`].
pub fn check_kelvin(kelvin: f64) -> std::result::Result<f64, String> {
    let (low, high) = KELVIN_RANGE;
    if kelvin.is_finite() && (low..=high).contains(&kelvin) {
        Ok(kelvin)
    } else {
        Err(format!(
            "must be a temperature between {low} and {high} K, not {kelvin}"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xy(kelvin: f64) -> (f64, f64) {
        let c = blackbody_xyz(kelvin);
        let s = c.x + c.y + c.z;
        (c.x / s, c.y / s)
    }

    /// Chromaticities of Planck's radiator from colour-science 0.4.7 (`sd_blackbody`, 1 nm,
    /// the same CIE table, its own integration; printed by `tools/cie_1931_table.py`), rounded
    /// to five decimals (±5·10⁻⁶). Ours sums at 5 nm, which on a spectrum this smooth moves x
    /// and y by under 10⁻⁵ (measured: at most 7·10⁻⁶ here): hence 2·10⁻⁵.
    #[test]
    fn chromaticity_matches_an_independent_implementation() {
        for (kelvin, x, y) in [
            (1000.0, 0.65275, 0.34446),
            (2000.0, 0.52668, 0.41330),
            (3200.0, 0.42336, 0.39895),
            (5000.0, 0.34510, 0.35161),
            (6504.0, 0.31347, 0.32357),
            (10000.0, 0.28063, 0.28829),
            (40000.0, 0.24720, 0.24472),
        ] {
            let (ox, oy) = xy(kelvin);
            assert!(
                (ox - x).abs() < 2e-4 && (oy - y).abs() < 2e-4,
                "{kelvin} K: ({ox}, {oy})"
            );
        }
    }

    /// D65 (x, y) = (0.31271, 0.32902) has a correlated colour temperature of 6504 K and lies
    /// Δuv = 0.0032 off the Planckian locus (CIE 1960 uv), the blackbody's known offset: the
    /// 6504 K blackbody must sit that far from D65. Tolerance 3·10⁻⁴: the published Δuv has
    /// four decimals (±5·10⁻⁵), a kelvin of CCT moves the locus point by 5·10⁻⁶, and the 5 nm
    /// sum moves it by under 10⁻⁵ (measured offset: 0.00321), so 3·10⁻⁴ is a wide margin.
    /// Near white: D65 itself is Rec.709's [1, 1, 1] (checked through the same matrix; the
    /// matrix is built from xy = (0.3127, 0.3290), whose rounding leaves 1.7·10⁻⁴), and every chromaticity within Δuv 0.0035 of it has
    /// max/min of its RGB ≤ 1.10 (a scan of that circle), so the 6504 K colour must too.
    #[test]
    fn d65_is_6504_k_with_the_known_offset() {
        let uv = |x: f64, y: f64| {
            let d = -2.0 * x + 12.0 * y + 3.0;
            (4.0 * x / d, 6.0 * y / d)
        };
        let (bx, by) = xy(6504.0);
        let ((bu, bv), (du, dv)) = (uv(bx, by), uv(0.31271, 0.32902));
        let offset = ((bu - du).powi(2) + (bv - dv).powi(2)).sqrt();
        assert!((offset - 0.0032).abs() < 3e-4, "Δuv = {offset}");
        let d65 = DVec3::new(0.31271 / 0.32902, 1.0, (1.0 - 0.31271 - 0.32902) / 0.32902);
        let rgb = XYZ_TO_RGB.map(|row| DVec3::from_array(row).dot(d65));
        assert!(rgb.iter().all(|c| (c - 1.0).abs() < 3e-4), "D65 → {rgb:?}");
        let white = blackbody_rgb(6504.0);
        assert!(white.max_element() / white.min_element() <= 1.10, "{white}");
    }

    /// Unit luminance at every temperature, clamped or not (f32 rounding of three components
    /// below 5 adds at most 3 · 5 · 2⁻²⁴ < 10⁻⁶), no negative component, and warm to cool.
    #[test]
    fn colours_have_unit_luminance_and_run_from_red_to_blue() {
        let mut last_ratio = f32::INFINITY;
        for kelvin in [
            1000.0, 1500.0, 1900.0, 2700.0, 4000.0, 6504.0, 12000.0, 40000.0,
        ] {
            let c = blackbody_rgb(kelvin);
            assert!(
                (c.as_dvec3().dot(LUMINANCE_709) - 1.0).abs() < 1e-6,
                "{kelvin} K: {c}"
            );
            assert!(c.min_element() >= 0.0, "{kelvin} K: {c}");
            let ratio = c.x / c.z.max(1e-6);
            assert!(
                ratio < last_ratio,
                "{kelvin} K is not bluer than the one before"
            );
            last_ratio = ratio;
        }
        assert_eq!(
            blackbody_rgb(1000.0).z,
            0.0,
            "1000 K lies outside Rec.709: blue clamped"
        );
    }

    #[test]
    fn temperatures_outside_the_range_are_refused() {
        for bad in [999.0, 40001.0, f64::NAN, f64::INFINITY, -5.0] {
            assert!(check_kelvin(bad).is_err(), "{bad}");
        }
        assert_eq!(check_kelvin(3200.0), Ok(3200.0));
    }
}
