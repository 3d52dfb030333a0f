//! `[[material]]` tables → [`NamedMaterial`]: which keys each type takes and what each key must be.

use super::check::{present, Check};
use super::raw::{RawMaterial, S};
use crate::error::Result;
use crate::material::{
    BlinnPhong, Distribution, Fresnel, Lambert, Masking, Material, Measured, Mirror, NamedMaterial,
    Phong, TorranceSparrow, TorranceSparrowParams, MIN_ALPHA,
};
use glam::Vec3;
use std::ops::Range;
use std::path::Path;

/// The material types, for the `unknown material type` message.
const TYPES: &str = "lambert, phong, blinn_phong, torrance_sparrow, measured, mirror";

/// Default `alpha` of a `torrance_sparrow` material (Mitsuba 3's default).
const DEFAULT_ALPHA: f64 = 0.1;

/// One table being checked: its span and the `material[i]` prefix of its keys.
struct Table<'a> {
    span: Range<usize>,
    prefix: String,
    raw: &'a RawMaterial,
}

impl Table<'_> {
    fn key(&self, k: &str) -> String {
        format!("{}.{k}", self.prefix)
    }
}

impl Check<'_> {
    pub(super) fn material(
        &self,
        m: &S<RawMaterial>,
        i: usize,
        base: &Path,
    ) -> Result<NamedMaterial> {
        let t = Table {
            span: m.span(),
            prefix: format!("material[{i}]"),
            raw: m.get_ref(),
        };
        let m = t.raw;
        let name = self
            .required(&m.name, &t.span, &t.key("name"))?
            .get_ref()
            .clone();
        let kind = self.required(&m.kind, &t.span, &t.key("type"))?;
        let keys = [
            present("name", &m.name),
            present("type", &m.kind),
            present("albedo", &m.albedo),
            present("diffuse", &m.diffuse),
            present("specular", &m.specular),
            present("exponent", &m.exponent),
            present("distribution", &m.distribution),
            present("alpha", &m.alpha),
            present("masking", &m.masking),
            present("eta", &m.eta),
            present("k", &m.k),
            present("ior", &m.ior),
            present("specular_reflectance", &m.specular_reflectance),
            present("diffuse_reflectance", &m.diffuse_reflectance),
            present("file", &m.file),
            present("reflectance", &m.reflectance),
        ];
        let kind_name = kind.get_ref().as_str();
        let allowed: &[&str] = match kind_name {
            "lambert" => &["albedo"],
            "phong" | "blinn_phong" => &["diffuse", "specular", "exponent"],
            "torrance_sparrow" => &[
                "distribution",
                "alpha",
                "masking",
                "eta",
                "k",
                "ior",
                "specular_reflectance",
                "diffuse_reflectance",
            ],
            "measured" => &["file"],
            "mirror" => &["reflectance"],
            other => {
                return Err(self.error(
                    &kind.span(),
                    &t.key("type"),
                    format!("unknown material type '{other}' ({TYPES})"),
                ))
            }
        };
        let allowed: Vec<&str> = ["name", "type"].iter().chain(allowed).copied().collect();
        self.only(
            &t.prefix,
            &keys,
            &allowed,
            &format!("a {kind_name} material"),
        )?;
        let model = match kind_name {
            "lambert" => Material::Lambert(Lambert {
                albedo: self.required_color(&t, &m.albedo, "albedo")?,
            }),
            "phong" | "blinn_phong" => {
                let diffuse = self.required_color(&t, &m.diffuse, "diffuse")?;
                let specular = self.required_color(&t, &m.specular, "specular")?;
                let exponent = self.non_negative(
                    self.required(&m.exponent, &t.span, &t.key("exponent"))?,
                    &t.key("exponent"),
                )?;
                if kind_name == "phong" {
                    Material::Phong(Phong {
                        diffuse,
                        specular,
                        exponent,
                    })
                } else {
                    Material::BlinnPhong(BlinnPhong {
                        diffuse,
                        specular,
                        exponent,
                    })
                }
            }
            "torrance_sparrow" => Material::TorranceSparrow(self.torrance_sparrow(&t)?),
            "mirror" => Material::Mirror(Mirror {
                reflectance: self.required_color(&t, &m.reflectance, "reflectance")?,
            }),
            _ => {
                let file = self.required(&m.file, &t.span, &t.key("file"))?;
                let measured = Measured::load(&base.join(file.get_ref()))
                    .map_err(|e| self.error(&file.span(), &t.key("file"), e.to_string()))?;
                Material::Measured(measured)
            }
        };
        Ok(NamedMaterial { name, model })
    }

    fn required_color(&self, t: &Table, value: &Option<S<[f64; 3]>>, key: &str) -> Result<Vec3> {
        self.color(self.required(value, &t.span, &t.key(key))?, &t.key(key))
    }

    fn torrance_sparrow(&self, t: &Table) -> Result<TorranceSparrow> {
        let m = t.raw;
        let distribution = match &m.distribution {
            None => Distribution::Beckmann,
            Some(v) => match v.get_ref().as_str() {
                "beckmann" => Distribution::Beckmann,
                "ggx" => Distribution::Ggx,
                other => {
                    return Err(self.error(
                        &v.span(),
                        &t.key("distribution"),
                        format!("unknown distribution '{other}' (beckmann, ggx)"),
                    ))
                }
            },
        };
        let masking = match &m.masking {
            None => Masking::Smith,
            Some(v) => match v.get_ref().as_str() {
                "smith" => Masking::Smith,
                "v_groove" => Masking::VGroove,
                other => {
                    return Err(self.error(
                        &v.span(),
                        &t.key("masking"),
                        format!("unknown masking '{other}' (smith, v_groove)"),
                    ))
                }
            },
        };
        let alpha = match &m.alpha {
            None => DEFAULT_ALPHA as f32,
            Some(v) => {
                let a = self.finite(v, &t.key("alpha"))?;
                if a <= 0.0 {
                    return Err(self.error(
                        &v.span(),
                        &t.key("alpha"),
                        format!("must be positive, got {a}"),
                    ));
                }
                if a < MIN_ALPHA {
                    return Err(self.error(
                        &v.span(),
                        &t.key("alpha"),
                        format!("{a:e} is below the smallest roughness 1e-6 (its peak 1/(πα²) would overflow f32); use a mirror"),
                    ));
                }
                a
            }
        };
        let fresnel = self.fresnel(t)?;
        let diffuse_reflectance =
            match (&m.diffuse_reflectance, fresnel) {
                (None, _) => Vec3::ZERO,
                (Some(v), Fresnel::Dielectric { .. }) => {
                    self.color(v, &t.key("diffuse_reflectance"))?
                }
                (Some(v), Fresnel::Conductor { .. }) => return Err(self.error(
                    &v.span(),
                    &t.key("diffuse_reflectance"),
                    "a diffuse base needs a dielectric coat (`ior`), not a conductor (`eta`, `k`)",
                )),
            };
        let specular_reflectance = match &m.specular_reflectance {
            None => Vec3::ONE,
            Some(v) => self.color(v, &t.key("specular_reflectance"))?,
        };
        Ok(TorranceSparrow::new(TorranceSparrowParams {
            distribution,
            alpha,
            masking,
            fresnel,
            specular_reflectance,
            diffuse_reflectance,
        }))
    }

    /// Exactly one of a conductor (`eta` and `k`) or a dielectric (`ior`).
    fn fresnel(&self, t: &Table) -> Result<Fresnel> {
        let m = t.raw;
        match (&m.eta, &m.k, &m.ior) {
            (Some(eta_raw), Some(k_raw), None) => {
                let eta = self.vec3(eta_raw, &t.key("eta"))?;
                if eta.min_element() <= 0.0 {
                    return Err(self.error(
                        &eta_raw.span(),
                        &t.key("eta"),
                        format!("the real part of the index must be positive, got {eta}"),
                    ));
                }
                let k = self.non_negative_vec3(k_raw, &t.key("k"), "extinction coefficients")?;
                Ok(Fresnel::Conductor { eta, k })
            }
            (None, None, Some(ior_raw)) => {
                let ior = self.finite(ior_raw, &t.key("ior"))?;
                if ior <= 0.0 {
                    return Err(self.error(
                        &ior_raw.span(),
                        &t.key("ior"),
                        format!("must be positive, got {ior}"),
                    ));
                }
                Ok(Fresnel::Dielectric { ior })
            }
            (_, _, Some(ior_raw)) => Err(self.error(
                &ior_raw.span(),
                &t.key("ior"),
                "give either a conductor (`eta` and `k`) or a dielectric (`ior`), not both",
            )),
            (Some(_), None, None) => Err(self.error(
                &t.span,
                &t.key("k"),
                "missing required key: a conductor needs both `eta` and `k`",
            )),
            (None, Some(_), None) => Err(self.error(
                &t.span,
                &t.key("eta"),
                "missing required key: a conductor needs both `eta` and `k`",
            )),
            (None, None, None) => Err(self.error(
                &t.span,
                &t.key("eta"),
                "a torrance_sparrow material needs a Fresnel term: `eta` and `k` (a conductor) or `ior` (a dielectric)",
            )),
        }
    }
}
