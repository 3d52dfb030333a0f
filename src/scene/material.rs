//! `[[material]]` tables → [`NamedMaterial`]: which keys each type takes and what each key must be.

use super::check::{present, Check, Present, Table};
use super::raw::{RawMaterial, Vec3Raw, S};
use crate::error::Result;
use crate::material::fluorescent::BLACK_LIGHT;
use crate::material::subsurface::{find_preset, PRESETS, PRESET_IOR};
use crate::material::{
    metallic_roughness, BlinnPhong, Brdf, Distribution, Fluorescent, Fresnel, Lambert, Masking,
    Material, Measured, Mirror, NamedMaterial, Phong, Subsurface, TorranceSparrow,
    TorranceSparrowParams, MIN_ALPHA,
};
use glam::Vec3;
use std::path::Path;

/// The material types, for the `unknown material type` message.
const TYPES: &str = "lambert, phong, blinn_phong, torrance_sparrow, gltf_pbr, measured, mirror, subsurface, fluorescent";

/// How far past 1 a fluorescent column (base albedo + re-emitted shares of one absorbed
/// channel) may sum: the rounding of a few decimal inputs to f32 (a few ulps of 1), not more.
const COLUMN_SLACK: f32 = 1e-6;

/// Default `alpha` of a `torrance_sparrow` material (Mitsuba 3's default).
const DEFAULT_ALPHA: f64 = 0.1;

type MaterialTable<'a> = Table<'a, RawMaterial>;

/// The keys present in a material table, for [`Check::only`].
fn keys(m: &RawMaterial) -> [Option<Present>; 25] {
    [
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
        present("base_color", &m.base_color),
        present("metallic", &m.metallic),
        present("roughness", &m.roughness),
        present("preset", &m.preset),
        present("sigma_s_prime", &m.sigma_s_prime),
        present("sigma_a", &m.sigma_a),
        present("scale", &m.scale),
        present("base", &m.base),
        present("reradiation", &m.reradiation),
    ]
}

/// The keys a material type takes besides `name` and `type`; `None` for an unknown type.
fn type_keys(kind: &str) -> Option<&'static [&'static str]> {
    Some(match kind {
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
        "gltf_pbr" => &["base_color", "metallic", "roughness"],
        "measured" => &["file"],
        "mirror" => &["reflectance"],
        "subsurface" => &[
            "preset",
            "sigma_s_prime",
            "sigma_a",
            "ior",
            "scale",
            "alpha",
        ],
        "fluorescent" => &["base", "reradiation", "preset"],
        _ => return None,
    })
}

impl Check<'_> {
    /// Material `i`: its name, its type, the keys that type takes and the model they make;
    /// a MERL file is relative to `base`.
    pub(super) fn material(
        &self,
        m: &S<RawMaterial>,
        i: usize,
        base: &Path,
    ) -> Result<NamedMaterial> {
        let t = Table::new(m, format!("material[{i}]"));
        let name = self
            .required(&t.raw.name, &t.span, &t.key("name"))?
            .get_ref()
            .clone();
        let kind = self.required(&t.raw.kind, &t.span, &t.key("type"))?;
        let kind_name = kind.get_ref().as_str();
        let Some(type_keys) = type_keys(kind_name) else {
            return Err(self.error(
                &kind.span(),
                &t.key("type"),
                format!("unknown material type '{kind_name}' ({TYPES})"),
            ));
        };
        let allowed: Vec<&str> = ["name", "type"].iter().chain(type_keys).copied().collect();
        self.only(
            &t.prefix,
            &keys(t.raw),
            &allowed,
            &format!("a {kind_name} material"),
        )?;
        let model = self.model(&t, kind_name, base)?;
        Ok(NamedMaterial::new(name, model))
    }

    /// The model of a material of the known type `kind_name`, from its keys.
    fn model(&self, t: &MaterialTable, kind_name: &str, base: &Path) -> Result<Material> {
        let m = t.raw;
        Ok(match kind_name {
            "lambert" => Material::Lambert(Lambert {
                albedo: self.required_color(t, &m.albedo, "albedo")?,
            }),
            "phong" | "blinn_phong" => self.phong_like(t, kind_name == "phong")?,
            "torrance_sparrow" => Material::TorranceSparrow(self.torrance_sparrow(t)?),
            "gltf_pbr" => self.gltf_pbr(t)?,
            "mirror" => Material::Mirror(Mirror {
                reflectance: self.required_color(t, &m.reflectance, "reflectance")?,
            }),
            "subsurface" => Material::Subsurface(self.subsurface(t)?),
            // The base is another material's: `resolve_fluorescent` puts it in.
            "fluorescent" => Material::Fluorescent(Fluorescent::new(
                Material::Lambert(Lambert { albedo: Vec3::ZERO }),
                self.reradiation(t)?,
            )),
            _ => Material::Measured(self.measured(t, base)?),
        })
    }

    /// `phong` (if `phong`) or `blinn_phong`: diffuse and specular colours and an exponent.
    fn phong_like(&self, t: &MaterialTable, phong: bool) -> Result<Material> {
        let m = t.raw;
        let diffuse = self.required_color(t, &m.diffuse, "diffuse")?;
        let specular = self.required_color(t, &m.specular, "specular")?;
        let exponent = self.non_negative(
            self.required(&m.exponent, &t.span, &t.key("exponent"))?,
            &t.key("exponent"),
        )?;
        Ok(if phong {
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
        })
    }

    /// `measured`: a MERL table read from `file` (relative to `base`).
    fn measured(&self, t: &MaterialTable, base: &Path) -> Result<Measured> {
        let file = self.required(&t.raw.file, &t.span, &t.key("file"))?;
        Measured::load(&base.join(file.get_ref()))
            .map_err(|e| self.error(&file.span(), &t.key("file"), e.to_string()))
    }

    /// `gltf_pbr`: glTF's metallic–roughness, `base_color` (RGB in [0, 1], default white),
    /// `metallic` and `roughness` (in [0, 1], defaults 1 and 1, as glTF's).
    fn gltf_pbr(&self, t: &MaterialTable) -> Result<Material> {
        let base = match &t.raw.base_color {
            None => Vec3::ONE,
            Some(v) => self.color(v, &t.key("base_color"))?,
        };
        if base.max_element() > 1.0 {
            return Err(self.error(
                &t.span_of(&t.raw.base_color),
                &t.key("base_color"),
                format!("must lie in [0, 1], got {base}"),
            ));
        }
        let fraction = |v: &Option<S<f64>>, name: &str| -> Result<f32> {
            v.as_ref().map_or(Ok(1.0), |v| {
                self.non_negative_at_most(v, &t.key(name), 1.0, "")
            })
        };
        let metallic = fraction(&t.raw.metallic, "metallic")?;
        let roughness = fraction(&t.raw.roughness, "roughness")?;
        Ok(metallic_roughness(base, metallic, roughness))
    }

    /// `subsurface`: a `preset` (Jensen et al. 2001's measured media) or both `sigma_s_prime`
    /// and `sigma_a` (mm⁻¹), `ior` (default 1.3), `scale` (mm per scene unit, default 1) and,
    /// with `alpha`, a GGX dielectric coat of that roughness.
    fn subsurface(&self, t: &MaterialTable) -> Result<Subsurface> {
        let m = t.raw;
        let (sigma_s_prime, sigma_a) = match (&m.preset, &m.sigma_s_prime, &m.sigma_a) {
            (Some(p), None, None) => {
                let Some(preset) = find_preset(p.get_ref()) else {
                    let names: Vec<_> = PRESETS.iter().map(|p| p.name).collect();
                    return Err(self.error(
                        &p.span(),
                        &t.key("preset"),
                        format!("unknown preset '{}' ({})", p.get_ref(), names.join(", ")),
                    ));
                };
                (
                    Vec3::from(preset.sigma_s_prime),
                    Vec3::from(preset.sigma_a),
                )
            }
            (None, Some(s), Some(a)) => {
                let what = "coefficients (mm⁻¹)";
                let s_value = self.non_negative_vec3(s, &t.key("sigma_s_prime"), what)?;
                let a_value = self.non_negative_vec3(a, &t.key("sigma_a"), what)?;
                if (s_value + a_value).min_element() <= 0.0 {
                    return Err(self.error(
                        &s.span(),
                        &t.key("sigma_s_prime"),
                        "sigma_s_prime + sigma_a must be positive in every channel (a medium that neither scatters nor absorbs has no profile)",
                    ));
                }
                (s_value, a_value)
            }
            (Some(p), _, _) => {
                return Err(self.error(
                    &p.span(),
                    &t.key("preset"),
                    "give either a `preset` or `sigma_s_prime` and `sigma_a`, not both",
                ))
            }
            (None, None, _) => {
                return Err(self.error(
                    &t.span,
                    &t.key("sigma_s_prime"),
                    "missing required key: a subsurface material needs a `preset` or `sigma_s_prime` and `sigma_a`",
                ))
            }
            (None, Some(_), None) => {
                return Err(self.error(
                    &t.span,
                    &t.key("sigma_a"),
                    "missing required key: `sigma_s_prime` needs `sigma_a` beside it",
                ))
            }
        };
        let positive = |v: &Option<S<f64>>, key: &str, default: f32| -> Result<f32> {
            let Some(v) = v else {
                return Ok(default);
            };
            let x = self.finite(v, &t.key(key))?;
            if x <= 0.0 {
                return Err(self.error(
                    &v.span(),
                    &t.key(key),
                    format!("must be positive, got {x}"),
                ));
            }
            Ok(x)
        };
        let ior = positive(&m.ior, "ior", PRESET_IOR)?;
        if !(1.0..=3.0).contains(&ior) {
            return Err(self.error(
                &t.span_of(&m.ior),
                &t.key("ior"),
                format!("must lie in [1, 3] for a subsurface material (the range of the dipole's diffuse Fresnel fit), got {ior}"),
            ));
        }
        let scale = positive(&m.scale, "scale", 1.0)?;
        let coat = match &m.alpha {
            None => None,
            Some(_) => Some(TorranceSparrow::new(TorranceSparrowParams {
                distribution: Distribution::Ggx,
                alpha: self.alpha(t)?,
                masking: Masking::Smith,
                fresnel: Fresnel::Dielectric { ior },
                specular_reflectance: Vec3::ONE,
                diffuse_reflectance: Vec3::ZERO,
            })),
        };
        Ok(Subsurface::new(sigma_s_prime, sigma_a, ior, scale, coat))
    }

    /// `fluorescent`'s re-emission matrix: `reradiation` (three rows, one per emitted channel,
    /// of the shares of each absorbed channel) or `preset = "black_light"`.
    fn reradiation(&self, t: &MaterialTable) -> Result<[[f32; 3]; 3]> {
        let m = t.raw;
        match (&m.reradiation, &m.preset) {
            (Some(rows), None) => {
                let key = t.key("reradiation");
                if rows.get_ref().len() != 3 {
                    return Err(self.error(
                        &rows.span(),
                        &key,
                        format!(
                            "must be 3 rows (emitted R, G, B) of 3 shares (absorbed R, G, B), got {} rows",
                            rows.get_ref().len()
                        ),
                    ));
                }
                let mut matrix = [[0.0; 3]; 3];
                for (row, raw) in matrix.iter_mut().zip(rows.get_ref()) {
                    let v = self.non_negative_vec3(&S::new(rows.span(), *raw), &key, "shares")?;
                    *row = v.to_array();
                }
                Ok(matrix)
            }
            (None, Some(p)) if p.get_ref() == "black_light" => Ok(BLACK_LIGHT),
            (None, Some(p)) => Err(self.error(
                &p.span(),
                &t.key("preset"),
                format!("unknown preset '{}' (black_light)", p.get_ref()),
            )),
            (Some(_), Some(p)) => Err(self.error(
                &p.span(),
                &t.key("preset"),
                "give either `reradiation` or a `preset`, not both",
            )),
            (None, None) => Err(self.error(
                &t.span,
                &t.key("reradiation"),
                "missing required key: a fluorescent material needs `reradiation` or `preset = \"black_light\"`",
            )),
        }
    }

    /// Gives each `fluorescent` material of `raw` (the `[[material]]` tables, whose models are
    /// `materials`, in order) its `base`: another of them, by name, that is not a mirror, a
    /// translucent or a fluorescent material; and checks that per absorbed channel the base's
    /// albedo and the re-emitted shares sum to at most 1.
    pub(super) fn resolve_fluorescent(
        &self,
        raw: &[S<RawMaterial>],
        materials: &mut [NamedMaterial],
    ) -> Result<()> {
        for (i, m) in raw.iter().enumerate() {
            let Material::Fluorescent(f) = &materials[i].model else {
                continue;
            };
            let t = Table::new(m, format!("material[{i}]"));
            let key = t.key("base");
            let name = self.required(&t.raw.base, &t.span, &key)?;
            let span = name.span();
            let Some(j) = materials.iter().position(|b| b.name == *name.get_ref()) else {
                return Err(self.error(
                    &span,
                    &key,
                    format!("no material is called '{}'", name.get_ref()),
                ));
            };
            let base = &materials[j];
            let unusable = match &base.model {
                Material::Mirror(_) => Some("a mirror (a delta is never shaded)"),
                Material::Subsurface(_) => Some("a subsurface material"),
                Material::Fluorescent(_) => Some("fluorescent itself"),
                _ => None,
            };
            if let Some(what) = unusable {
                return Err(self.error(
                    &span,
                    &key,
                    format!("'{}' is {what}: the base must be a reflectance model (lambert, phong, blinn_phong, torrance_sparrow, gltf_pbr, measured)", base.name),
                ));
            }
            if base.maps.is_some() {
                return Err(self.error(
                    &span,
                    &key,
                    format!(
                        "'{}' is textured (glTF): a fluorescent base must be uniform",
                        base.name
                    ),
                ));
            }
            let albedo = base.model.ambient_albedo();
            for (c, channel) in ["red", "green", "blue"].iter().enumerate() {
                let column: f32 = f.reradiation.iter().map(|row| row[c]).sum();
                if albedo[c] + column > 1.0 + COLUMN_SLACK {
                    return Err(self.error(
                        &t.span_of(&t.raw.reradiation),
                        &t.key("reradiation"),
                        format!(
                            "of absorbed {channel}, the base '{}' reflects {} and this re-emits {column}: together past 1 (light would be created); lower the shares or the base's {channel}",
                            base.name, albedo[c]
                        ),
                    ));
                }
            }
            let model = Material::Fluorescent(Fluorescent::new(base.model.clone(), f.reradiation));
            materials[i].model = model;
        }
        Ok(())
    }

    /// A required colour key.
    fn required_color(
        &self,
        t: &MaterialTable,
        value: &Option<S<Vec3Raw>>,
        key: &str,
    ) -> Result<Vec3> {
        self.color(self.required(value, &t.span, &t.key(key))?, &t.key(key))
    }

    /// `torrance_sparrow`: distribution, roughness, masking, Fresnel term and the two
    /// reflectances, with their defaults.
    fn torrance_sparrow(&self, t: &MaterialTable) -> Result<TorranceSparrow> {
        let distribution = self.distribution(t)?;
        let masking = self.masking(t)?;
        let alpha = self.alpha(t)?;
        let fresnel = self.fresnel(t)?;
        let diffuse_reflectance = self.diffuse_reflectance(t, fresnel)?;
        let specular_reflectance = match &t.raw.specular_reflectance {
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

    /// `distribution`: `beckmann` (the default) or `ggx`.
    fn distribution(&self, t: &MaterialTable) -> Result<Distribution> {
        let Some(v) = &t.raw.distribution else {
            return Ok(Distribution::Beckmann);
        };
        match v.get_ref().as_str() {
            "beckmann" => Ok(Distribution::Beckmann),
            "ggx" => Ok(Distribution::Ggx),
            other => Err(self.error(
                &v.span(),
                &t.key("distribution"),
                format!("unknown distribution '{other}' (beckmann, ggx)"),
            )),
        }
    }

    /// `masking`: `smith` (the default) or `v_groove`.
    fn masking(&self, t: &MaterialTable) -> Result<Masking> {
        let Some(v) = &t.raw.masking else {
            return Ok(Masking::Smith);
        };
        match v.get_ref().as_str() {
            "smith" => Ok(Masking::Smith),
            "v_groove" => Ok(Masking::VGroove),
            other => Err(self.error(
                &v.span(),
                &t.key("masking"),
                format!("unknown masking '{other}' (smith, v_groove)"),
            )),
        }
    }

    /// `alpha`: positive and at least [`MIN_ALPHA`]; [`DEFAULT_ALPHA`] if absent.
    fn alpha(&self, t: &MaterialTable) -> Result<f32> {
        let Some(v) = &t.raw.alpha else {
            return Ok(DEFAULT_ALPHA as f32);
        };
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
        Ok(a)
    }

    /// `diffuse_reflectance`: a colour under a dielectric coat only; black if absent.
    fn diffuse_reflectance(&self, t: &MaterialTable, fresnel: Fresnel) -> Result<Vec3> {
        match (&t.raw.diffuse_reflectance, fresnel) {
            (None, _) => Ok(Vec3::ZERO),
            (Some(v), Fresnel::Dielectric { .. }) => self.color(v, &t.key("diffuse_reflectance")),
            (Some(v), Fresnel::Conductor { .. }) => Err(self.error(
                &v.span(),
                &t.key("diffuse_reflectance"),
                "a diffuse base needs a dielectric coat (`ior`), not a conductor (`eta`, `k`)",
            )),
        }
    }

    /// Exactly one of a conductor (`eta` and `k`) or a dielectric (`ior`).
    fn fresnel(&self, t: &MaterialTable) -> Result<Fresnel> {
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
