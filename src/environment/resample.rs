//! Box downsampling of lat-long maps that preserves power: each output texel is the
//! solid-angle-weighted mean of the `factor × factor` input texels it covers,
//! `L_out = Σ L·ΔΩ / Σ ΔΩ`. The output texel's solid angle is exactly the sum of theirs (the
//! cos θ edges coincide), so `Σ L·ΔΩ` over the map, the irradiance it casts and every SH
//! projection of order ≪ the new resolution are kept.

use super::LatLong;

impl LatLong {
    /// This map shrunk by `factor` in both directions (see the module docs).
    ///
    /// # Panics
    /// If `factor` is 0 or does not divide both the width and the height.
    #[must_use]
    pub fn downsampled(&self, factor: usize) -> LatLong {
        assert!(
            factor > 0 && self.width % factor == 0 && self.height % factor == 0,
            "factor {factor} does not divide {}×{}",
            self.width,
            self.height
        );
        let (width, height) = (self.width / factor, self.height / factor);
        let mut data = Vec::with_capacity(width * height);
        for row in 0..height {
            for column in 0..width {
                let (mut sum, mut omega) = (glam::DVec3::ZERO, 0.0);
                for j in row * factor..(row + 1) * factor {
                    let solid_angle = self.texel_solid_angle(j);
                    for i in column * factor..(column + 1) * factor {
                        sum += self.data[j * self.width + i].as_dvec3() * solid_angle;
                    }
                    omega += solid_angle * factor as f64;
                }
                data.push((sum / omega).as_vec3());
            }
        }
        LatLong {
            width,
            height,
            data,
        }
    }
}
