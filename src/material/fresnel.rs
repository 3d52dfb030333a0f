//! Exact unpolarised Fresnel reflectance, from outside (a medium of index 1) onto a dielectric of
//! real index η or a conductor of complex index η + ik (Born & Wolf, *Principles of Optics*
//! §1.5 and §14.2; the conductor form as in pbrt-v3's `FrConductor`). Computed in f64;
//! `cos_i` in (0, 1].

use glam::DVec3;

/// The Fresnel term of a [`TorranceSparrow`](super::TorranceSparrow) surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fresnel {
    /// A conductor: complex index `eta + i·k` per RGB channel (η > 0, k ≥ 0).
    Conductor { eta: glam::Vec3, k: glam::Vec3 },
    /// A dielectric of index `ior` (> 0) under a medium of index 1 (Mitsuba's `int_ior`, `ext_ior = 1`).
    Dielectric { ior: f32 },
}

impl Fresnel {
    /// The reflectance per channel at the cosine `cos_i` between the direction and the facet normal.
    #[inline]
    pub fn eval(&self, cos_i: f64) -> DVec3 {
        match *self {
            Fresnel::Conductor { eta, k } => DVec3::new(
                conductor(cos_i, eta.x as f64, k.x as f64),
                conductor(cos_i, eta.y as f64, k.y as f64),
                conductor(cos_i, eta.z as f64, k.z as f64),
            ),
            Fresnel::Dielectric { ior } => DVec3::splat(dielectric(cos_i, ior as f64)),
        }
    }
}

/// Unpolarised reflectance of a dielectric of index `eta` seen from index 1; 1 under total
/// internal reflection (η < 1 at grazing incidence).
#[inline]
pub fn dielectric(cos_i: f64, eta: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Unpolarised reflectance of a conductor of complex index `eta + i·k` seen from index 1.
#[inline]
pub fn conductor(cos_i: f64, eta: f64, k: f64) -> f64 {
    let cos2 = (cos_i * cos_i).min(1.0);
    let sin2 = 1.0 - cos2;
    let (eta2, k2) = (eta * eta, k * k);
    let t0 = eta2 - k2 - sin2;
    let a2b2 = (t0 * t0 + 4.0 * eta2 * k2).sqrt();
    let t1 = a2b2 + cos2;
    let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
    let t2 = 2.0 * a * cos_i.max(0.0);
    let t3 = cos2 * a2b2 + sin2 * sin2;
    let t4 = t2 * sin2;
    // Both denominators are positive for η > 0 and cos_i > 0 (t1 ≥ cos²θ, t3 ≥ sin⁴θ + cos²θ·η²…).
    if t1 + t2 <= 0.0 || t3 + t4 <= 0.0 {
        return 1.0;
    }
    let rs = (t1 - t2) / (t1 + t2);
    let rp = rs * (t3 - t4) / (t3 + t4);
    (0.5 * (rs + rp)).clamp(0.0, 1.0)
}

/// The cosine-weighted hemispherical average `2∫₀¹ F(c)·c dc` of the dielectric reflectance
/// (midpoint rule, 4096 intervals: error ≪ 1e-6 for a function this smooth).
pub fn dielectric_average(eta: f64) -> f64 {
    const N: usize = 4096;
    (0..N)
        .map(|i| {
            let c = (i as f64 + 0.5) / N as f64;
            dielectric(c, eta) * c
        })
        .sum::<f64>()
        * 2.0
        / N as f64
}
