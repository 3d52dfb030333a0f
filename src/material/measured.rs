//! Measured isotropic reflectance in the MERL BRDF database format (Matusik, Pfister, Brand,
//! McMillan 2003, "A data-driven reflectance model"): a table of `f` over the half/difference
//! angles of Rusinkiewicz (1998), `(θh, θd, φd)`, evaluated by trilinear interpolation.
//!
//! **File layout** (little-endian): three `i32` dimensions `90, 90, 180` (θh, θd, φd), then
//! `3·90·90·180` `f64` values, channel-major (every red value, then green, then blue); within a
//! channel the index is `φd + 180·(θd + 90·θh)`. Each value is multiplied by MERL's per-channel
//! scale (red 1/1500, green 1.15/1500, blue 1.66/1500). Negative (MERL's mark for missing data)
//! and non-finite entries are read as 0.
//!
//! **Coordinates**, as MERL's `BRDFRead.cpp`: `h = normalize(wi + wo)`; `θh` its angle to the
//! normal; `wi` rotated by −φh about the normal and −θh about the binormal gives the difference
//! vector, of polar angles `(θd, φd)`, with `φd` folded into [0, π) by reciprocity
//! (`f(φd + π) = f(φd)`). Sample `i` of θh lies at `θh = (i/90)²·π/2` (MERL's square-root
//! mapping), sample `j` of θd at `j/90·π/2`, sample `k` of φd at `k/180·π`. MERL's reference
//! lookup truncates to the sample below; we interpolate between neighbours (at the sample points
//! both agree). **Edges**: θh and θd beyond their last samples (θh > 86.2°, θd > 89°) hold the
//! last sample's value (clamped, no extrapolation); φd wraps around (π ≡ 0).
//! All coordinate arithmetic is f64, so the result is symmetric in `wo` and `wi` to f32 rounding.
//!
//! Parameter: `file` (relative to the scene file). `ambient_albedo` is the hemispherical albedo
//! at normal incidence `∫ f(n, wi) cosθi dωi`, by a 128 × 128 stratified cosine-weighted midpoint
//! rule at load. Sampling is cosine-weighted (the simple choice: robust for any table, but noisy
//! for shiny materials). [`write_merl`] tabulates any function into this layout.

use super::{sample_cosine, Brdf, LobeWidth};
use crate::error::{Error, Result};
use glam::{DVec3, Vec3};
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Table sizes: θh, θd, φd.
pub const MERL_DIMENSIONS: [usize; 3] = [90, 90, 180];
/// MERL's per-channel scale factors.
pub const MERL_SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];
const CELLS: usize = 90 * 90 * 180;
/// The size of a MERL file in bytes: the header and three channels of f64.
pub const MERL_FILE_BYTES: usize = 12 + 8 * 3 * CELLS;

/// A tabulated BRDF; cloning shares the table.
#[derive(Clone)]
pub struct Measured {
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// Scaled RGB values, index `φd + 180·(θd + 90·θh)`.
    table: Arc<[[f32; 3]]>,
    ambient: Vec3,
}

impl std::fmt::Debug for Measured {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Measured({}, albedo {})",
            self.path.display(),
            self.ambient
        )
    }
}

impl PartialEq for Measured {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.table, &other.table) || self.table[..] == other.table[..]
    }
}

impl Measured {
    /// Reads a MERL `.binary` file; the error names the file and what is wrong with it.
    pub fn load(path: &Path) -> Result<Measured> {
        // A MERL table has a fixed size: anything longer is refused before it is read.
        let bytes = crate::io::read_input(path, "MERL BRDF", MERL_FILE_BYTES as u64)?;
        if bytes.len() < 12 {
            return Err(Error::file(
                path,
                format!(
                    "truncated MERL BRDF: expected {MERL_FILE_BYTES} bytes, got {}",
                    bytes.len()
                ),
            ));
        }
        let dim = |i: usize| i32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().unwrap());
        let dims = [dim(0), dim(1), dim(2)];
        if dims
            .iter()
            .zip(MERL_DIMENSIONS)
            .any(|(&d, e)| d as i64 != e as i64)
        {
            return Err(Error::file(
                path,
                format!(
                    "wrong MERL BRDF dimensions {}×{}×{} (θh×θd×φd), expected 90×90×180",
                    dims[0], dims[1], dims[2]
                ),
            ));
        }
        if bytes.len() != MERL_FILE_BYTES {
            let what = if bytes.len() < MERL_FILE_BYTES {
                "truncated"
            } else {
                "oversized"
            };
            return Err(Error::file(
                path,
                format!(
                    "{what} MERL BRDF: expected {MERL_FILE_BYTES} bytes, got {}",
                    bytes.len()
                ),
            ));
        }
        let value = |channel: usize, cell: usize| {
            let at = 12 + 8 * (channel * CELLS + cell);
            let v = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) * MERL_SCALE[channel];
            if v.is_finite() && v > 0.0 {
                v as f32
            } else {
                0.0
            }
        };
        let table: Arc<[[f32; 3]]> = (0..CELLS)
            .map(|cell| [value(0, cell), value(1, cell), value(2, cell)])
            .collect();
        let mut measured = Measured {
            path: path.to_path_buf(),
            table,
            ambient: Vec3::ZERO,
        };
        measured.ambient = measured.normal_albedo();
        Ok(measured)
    }

    /// `∫ f(n, wi) cosθi dωi` by a 128 × 128 stratified midpoint rule in cosine-warped coordinates.
    fn normal_albedo(&self) -> Vec3 {
        const N: usize = 128;
        let mut sum = DVec3::ZERO;
        for i in 0..N {
            for j in 0..N {
                let u = ((i as f32 + 0.5) / N as f32, (j as f32 + 0.5) / N as f32);
                sum += self.eval(Vec3::Z, sample_cosine(u)).as_dvec3();
            }
        }
        (sum * (PI / (N * N) as f64)).as_vec3()
    }

    /// Trilinear interpolation at fractional table coordinates (θh and θd clamped to the last
    /// sample, φd wrapped).
    fn lookup(&self, theta_h: f64, theta_d: f64, phi_d: f64) -> DVec3 {
        let clamp_axis = |x: f64, last: usize| {
            let x = x.clamp(0.0, last as f64);
            let i = (x.floor() as usize).min(last - 1);
            (i, x - i as f64)
        };
        let (h0, fh) = clamp_axis((theta_h / FRAC_PI_2).max(0.0).sqrt() * 90.0, 89);
        let (d0, fd) = clamp_axis(theta_d / FRAC_PI_2 * 90.0, 89);
        let p = (phi_d / PI * 180.0).rem_euclid(180.0);
        let p0 = (p.floor() as usize).min(179);
        let (fp, p1) = (p - p0 as f64, (p0 + 1) % 180);
        let mut sum = DVec3::ZERO;
        for (h, wh) in [(h0, 1.0 - fh), (h0 + 1, fh)] {
            for (d, wd) in [(d0, 1.0 - fd), (d0 + 1, fd)] {
                for (q, wq) in [(p0, 1.0 - fp), (p1, fp)] {
                    let w = wh * wd * wq;
                    if w != 0.0 {
                        let v = self.table[q + 180 * (d + 90 * h)];
                        sum += DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64) * w;
                    }
                }
            }
        }
        sum
    }
}

/// The half/difference angles `(θh, θd, φd)` of a direction pair (f64, unit inputs).
fn half_diff(wi: DVec3, wo: DVec3) -> Option<(f64, f64, f64)> {
    let h = (wi + wo).try_normalize()?;
    let theta_h = (h.x * h.x + h.y * h.y).sqrt().atan2(h.z);
    let phi_h = h.y.atan2(h.x);
    // Rotate wi by −φh about z, then by −θh about y.
    let (s, c) = phi_h.sin_cos();
    let v = DVec3::new(wi.x * c + wi.y * s, wi.y * c - wi.x * s, wi.z);
    let (s, c) = theta_h.sin_cos();
    let d = DVec3::new(v.x * c - v.z * s, v.y, v.x * s + v.z * c);
    let theta_d = (d.x * d.x + d.y * d.y).sqrt().atan2(d.z);
    Some((theta_h, theta_d, d.y.atan2(d.x)))
}

/// The direction pair `(wo, wi)` at half/difference angles `(θh, θd, φd)` with φh = 0.
fn from_half_diff(theta_h: f64, theta_d: f64, phi_d: f64) -> (DVec3, DVec3) {
    let d = DVec3::new(
        theta_d.sin() * phi_d.cos(),
        theta_d.sin() * phi_d.sin(),
        theta_d.cos(),
    );
    let (s, c) = theta_h.sin_cos();
    let wi = DVec3::new(d.x * c + d.z * s, d.y, -d.x * s + d.z * c);
    let h = DVec3::new(s, 0.0, c);
    (2.0 * wi.dot(h) * h - wi, wi)
}

/// Tabulates `f(wo, wi)` (RGB, local frame) into a MERL file at `path`, at the sample points of
/// the table. `f` is called for every cell, including pairs with a direction below the surface
/// (θh + θd > 90°): a function that continues smoothly there keeps the interpolation near the
/// horizon exact; one that returns 0 there darkens the last cells' neighbours.
pub fn write_merl(path: &Path, f: impl Fn(Vec3, Vec3) -> Vec3) -> Result<()> {
    let mut channels: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(CELLS)).collect();
    for h in 0..90 {
        let theta_h = (h as f64 / 90.0).powi(2) * FRAC_PI_2;
        for d in 0..90 {
            let theta_d = d as f64 / 90.0 * FRAC_PI_2;
            for p in 0..180 {
                let (wo, wi) = from_half_diff(theta_h, theta_d, p as f64 / 180.0 * PI);
                let value = f(wo.as_vec3(), wi.as_vec3());
                for (c, channel) in channels.iter_mut().enumerate() {
                    channel.push(value[c] as f64 / MERL_SCALE[c]);
                }
            }
        }
    }
    let mut bytes = Vec::with_capacity(MERL_FILE_BYTES);
    for d in MERL_DIMENSIONS {
        bytes.extend_from_slice(&(d as i32).to_le_bytes());
    }
    for v in channels.iter().flatten() {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::write(path, bytes).map_err(|e| Error::file(path, format!("cannot write: {e}")))
}

impl Brdf for Measured {
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        let (wo, wi) = (wo.as_dvec3().normalize(), wi.as_dvec3().normalize());
        match half_diff(wi, wo) {
            Some((theta_h, theta_d, phi_d)) => self.lookup(theta_h, theta_d, phi_d).as_vec3(),
            None => Vec3::ZERO,
        }
    }
    fn ambient_albedo(&self) -> Vec3 {
        self.ambient
    }
    fn has_specular(&self) -> bool {
        true
    }
    /// A table has no exponent: order 8, which keeps a Phong lobe up to n ≈ 10.
    fn lobe_width(&self) -> LobeWidth {
        LobeWidth::Order {
            order: 8,
            why: "auto: a measured BRDF has no exponent; order 8 keeps a Phong lobe up to n ≈ 10"
                .to_string(),
        }
    }
    /// Cosine sampling: `f·cosθ/pdf = π·f`.
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        let wi = sample_cosine(u);
        (wo.z > 0.0 && wi.z > 0.0).then(|| (wi, self.eval(wo, wi) * std::f32::consts::PI))
    }
    fn pdf(&self, _wo: Vec3, wi: Vec3) -> f32 {
        wi.z.max(0.0) * std::f32::consts::FRAC_1_PI
    }
}
