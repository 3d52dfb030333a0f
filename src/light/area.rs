//! Area lights: a quad, a disk or a sphere that emits radiance `L` (W/m²/sr, times the light's
//! colour) from every point of its surface, on the side its normal faces (both sides if
//! two-sided; a sphere outwards). Unlike a point light an emitter has extent: it casts soft
//! shadows, and the camera sees it, directly and in mirrors.
//!
//! Direct light from an emitter is sampled from the point it lights: a uniform point on the
//! quad or disk (pdf 1/A), or a uniform direction in the cone the sphere subtends (pdf
//! 1/Ω, Ω = 2π(1 − cos θmax)). [`Emitter::sample`] returns it as an [`Incident`] whose
//! `irradiance` is the single-sample estimate at unit radiance, `cos θ_l·A/d²` or `Ω`, so the
//! shared estimator `f·cos θi·irradiance` is unbiased for every light type alike.

use super::Incident;
use crate::geometry::turns::sin_cos_turns;
use crate::geometry::Emitter;
use glam::Vec3;

/// How far short of a sampled emitter point a shadow ray stops (relative to its length), so
/// that it does not find the emitter itself: occluders closer to the emitter than 1e-4 of the
/// distance are not seen.
pub const SHADOW_SHORTENING: f32 = 1e-4;

impl Emitter {
    /// One sample of the light reaching `p` for the uniform pair `u` (module docs); `None`
    /// where the sample sends nothing (the back of a one-sided emitter, a point inside the
    /// sphere or on the emitter).
    #[inline]
    pub fn sample(&self, p: Vec3, u: (f32, f32)) -> Option<Incident> {
        match *self {
            Emitter::Mesh(ref mesh) => {
                let (i, u0) = mesh.pick(u.0);
                let [a, b, c] = mesh.triangles[i];
                // Uniform in the triangle: b0 = 1 − √u0, b1 = u1·√u0.
                let s = u0.sqrt();
                let point = a * (1.0 - s) + b * (u.1 * s) + c * (s * (1.0 - u.1));
                let n = (b - a).cross(c - a).normalize();
                planar(p, point, n, mesh.area, mesh.two_sided)
            }
            Emitter::Quad {
                corner,
                u: eu,
                v: ev,
                two_sided,
            } => {
                let n = eu.cross(ev);
                let area = n.length();
                let point = corner + eu * u.0 + ev * u.1;
                planar(p, point, n / area, area, two_sided)
            }
            Emitter::Disk {
                center,
                normal,
                radius,
                two_sided,
            } => {
                let (x, y) = concentric_disk(u);
                let (t, b) = normal.any_orthonormal_pair();
                let point = center + (t * x + b * y) * radius;
                let area = std::f32::consts::PI * radius * radius;
                planar(p, point, normal, area, two_sided)
            }
            Emitter::Sphere { center, radius } => sphere(p, center, radius, u),
        }
    }
}

impl Emitter {
    /// The solid-angle pdf with which [`sample`](Self::sample) from `p` picks direction `wi`
    /// that meets the emitter at `hit` (unit normal `normal` there, either side): d²/(|cos|·A)
    /// for a quad, disk or mesh, 1/Ω for a sphere (0 from inside it).
    pub fn pdf(&self, p: Vec3, wi: Vec3, hit: Vec3, normal: Vec3) -> f32 {
        match *self {
            Emitter::Sphere { center, radius } => {
                let dc = super::length(center - p);
                if dc <= radius {
                    return 0.0;
                }
                let s2 = (radius / dc) * (radius / dc);
                let one_minus_cos_max = s2 / (1.0 + (1.0 - s2).max(0.0).sqrt());
                1.0 / (std::f32::consts::TAU * one_minus_cos_max)
            }
            _ => {
                let d = super::length(hit - p);
                let cosine = wi.dot(normal).abs();
                if cosine == 0.0 {
                    return 0.0;
                }
                d * d / (cosine * self.area())
            }
        }
    }
}

/// A point `point` of a planar emitter with unit normal `n` and area `area`, seen from `p`.
#[inline]
fn planar(p: Vec3, point: Vec3, n: Vec3, area: f32, two_sided: bool) -> Option<Incident> {
    let to_light = point - p;
    let distance = super::length(to_light);
    if distance == 0.0 {
        return None;
    }
    let wi = to_light / distance;
    let cosine = -wi.dot(n);
    let cosine = if two_sided { cosine.abs() } else { cosine };
    if cosine <= 0.0 {
        return None;
    }
    Some(Incident {
        wi,
        distance,
        irradiance: cosine * area / (distance * distance),
    })
}

/// A direction in the cone the sphere subtends from `p`, uniform in solid angle, and the
/// distance to the sphere along it (the near intersection).
#[inline]
fn sphere(p: Vec3, center: Vec3, radius: f32, u: (f32, f32)) -> Option<Incident> {
    let to_center = center - p;
    let dc = super::length(to_center);
    if dc <= radius {
        return None;
    }
    let axis = to_center / dc;
    // 1 − cos θmax = 1 − √(1 − s²), s = r/dc, computed as s²/(1 + √(1 − s²)): no cancellation
    // for a small or distant sphere.
    let s2 = (radius / dc) * (radius / dc);
    let one_minus_cos_max = s2 / (1.0 + (1.0 - s2).max(0.0).sqrt());
    let one_minus_cos = u.0 * one_minus_cos_max;
    let cos = 1.0 - one_minus_cos;
    let sin = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let (sin_phi, cos_phi) = sin_cos_turns(u.1);
    let (t, b) = axis.any_orthonormal_pair();
    let wi = (axis * cos + (t * cos_phi + b * sin_phi) * sin).normalize();
    // The near root of |p + t·wi − c| = r: t = dc·cos − √(r² − dc²·sin²), written so that the
    // square root does not cancel (Haines et al., Ray Tracing Gems ch. 7).
    let along = to_center.dot(wi);
    let h = radius * radius - (to_center - wi * along).length_squared();
    let distance = along - h.max(0.0).sqrt();
    Some(Incident {
        wi,
        distance: distance.max(0.0),
        irradiance: std::f32::consts::TAU * one_minus_cos_max,
    })
}

/// Shirley and Chiu's concentric map of the unit square onto the unit disk (area-preserving
/// and continuous, so stratified points stay stratified).
#[inline]
fn concentric_disk(u: (f32, f32)) -> (f32, f32) {
    let (a, b) = (2.0 * u.0 - 1.0, 2.0 * u.1 - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let quarter = std::f32::consts::FRAC_PI_4;
    let (r, theta) = if a.abs() > b.abs() {
        (a, quarter * (b / a))
    } else {
        (b, 2.0 * quarter - quarter * (a / b))
    };
    (r * theta.cos(), r * theta.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mean over a 64×64 grid of sample pairs (midpoints): the quadrature the estimates are
    /// unbiased for.
    fn mean_irradiance(e: &Emitter, p: Vec3, normal: Vec3) -> f64 {
        let n = 64;
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                if let Some(s) = e.sample(p, u) {
                    sum += (s.irradiance * s.wi.dot(normal).max(0.0)) as f64;
                }
            }
        }
        sum / (n * n) as f64
    }

    /// On the axis of a disk of radius r at height h, facing it: E = π L r²/(r² + h²).
    /// Tolerance: a 64² midpoint rule of a smooth integrand, measured 1e-4 relative; 1e-3.
    #[test]
    fn a_disk_gives_its_form_factor_on_its_axis() {
        let disk = |normal: Vec3, two_sided: bool| Emitter::Disk {
            center: Vec3::new(0.0, 2.0, 0.0),
            normal,
            radius: 0.5,
            two_sided,
        };
        let got = mean_irradiance(&disk(-Vec3::Y, false), Vec3::ZERO, Vec3::Y);
        let want = std::f64::consts::PI * 0.25 / (0.25 + 4.0);
        assert!((got / want - 1.0).abs() < 1e-3, "{got} vs {want}");
        // Its back sends nothing; two-sided it does.
        assert_eq!(
            mean_irradiance(&disk(Vec3::Y, false), Vec3::ZERO, Vec3::Y),
            0.0
        );
        let both = disk(Vec3::Y, true);
        assert!((mean_irradiance(&both, Vec3::ZERO, Vec3::Y) / want - 1.0).abs() < 1e-3);
    }

    /// A sphere of radius r at distance d from a surface facing it: E = π L (r/d)² (its cone
    /// sampled in solid angle, so every sample is exact up to the cosine: 1e-4).
    #[test]
    fn a_sphere_gives_pi_l_sin2() {
        let sphere = Emitter::Sphere {
            center: Vec3::new(0.0, 3.0, 0.0),
            radius: 1.0,
        };
        let got = mean_irradiance(&sphere, Vec3::ZERO, Vec3::Y);
        let want = std::f64::consts::PI / 9.0;
        assert!((got / want - 1.0).abs() < 1e-4, "{got} vs {want}");
        assert!(sphere
            .sample(Vec3::new(0.0, 3.5, 0.0), (0.5, 0.5))
            .is_none());
        // The sampled distance reaches the sphere: |p + d·wi − c| = r.
        let s = sphere.sample(Vec3::ZERO, (0.7, 0.3)).unwrap();
        let on = s.wi * s.distance - Vec3::new(0.0, 3.0, 0.0);
        assert!((on.length() - 1.0).abs() < 1e-5, "{}", on.length());
    }

    #[test]
    fn the_concentric_map_stays_in_the_disk_and_keeps_area() {
        let n = 200;
        let mut inside_half = 0;
        for i in 0..n {
            for j in 0..n {
                let (x, y) =
                    concentric_disk(((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32));
                let r2 = x * x + y * y;
                assert!(r2 <= 1.0 + 1e-6);
                inside_half += usize::from(r2 < 0.25);
            }
        }
        // A quarter of the area lies within radius 1/2 (area-preserving), to the grid's 1/n.
        let share = inside_half as f64 / (n * n) as f64;
        assert!((share - 0.25).abs() < 0.01, "{share}");
    }
}
