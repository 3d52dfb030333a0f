//! Raw scene → validated [`Scene`]: every check that can name a file, a line and a key.

use super::check::{present, Check};
use super::raw::{RawAmbient, RawCamera, RawLight, RawRender, RawScene, RawShape, S};
use super::{
    PixelSampler, RenderSettings, Scene, ShOrder, Source, MAX_BOUNCES, MAX_SH_ORDER, MAX_SPP,
};
use crate::error::Result;
use crate::geometry::{load_obj, Camera, Shading, Shape, ShapeGeometry};
use crate::light::{Ambient, Light, LightKind};
use crate::material::NamedMaterial;
use glam::Vec3;
use std::path::Path;
use std::sync::Arc;

const MAX_SH_ORDER_I64: i64 = MAX_SH_ORDER as i64;

/// The largest image side accepted, so that a typo cannot ask for terabytes.
pub const MAX_IMAGE_SIDE: i64 = 1 << 15;

pub(super) fn load(source: &Source, base: &Path) -> Result<Scene> {
    let raw: RawScene = source.parse()?;
    let check = Check { source };
    let render = match &raw.render {
        Some(r) => check.render(r.get_ref())?,
        None => RenderSettings::default(),
    };
    let camera = match &raw.camera {
        Some(c) => check.camera(c)?,
        None => return Err(check.error(&(0..0), "camera", "missing required table [camera]")),
    };
    let mut materials: Vec<NamedMaterial> = Vec::new();
    for (i, m) in raw.material.iter().enumerate() {
        let material = check.material(m, i, base)?;
        if materials.iter().any(|other| other.name == material.name) {
            return Err(check.error(
                &m.span(),
                &format!("material[{i}].name"),
                format!("duplicate material name '{}'", material.name),
            ));
        }
        materials.push(material);
    }
    let shapes = raw
        .shape
        .iter()
        .enumerate()
        .map(|(i, s)| check.shape(s, i, &materials, base))
        .collect::<Result<Vec<_>>>()?;
    let mut lights: Vec<Light> = Vec::new();
    for (i, l) in raw.light.iter().enumerate() {
        let light = check.light(l, i)?;
        if lights.iter().any(|other| other.name == light.name) {
            return Err(check.error(
                &l.span(),
                &format!("light[{i}].name"),
                format!("duplicate light name '{}'", light.name),
            ));
        }
        lights.push(light);
    }
    let ambient = raw.ambient.as_ref().map(|a| check.ambient(a)).transpose()?;
    let environment = raw
        .environment
        .as_ref()
        .map(|e| check.environment(e, base))
        .transpose()?;
    Ok(Scene {
        name: source.name.clone(),
        render,
        camera,
        materials,
        shapes,
        lights,
        ambient,
        environment,
    })
}

impl Check<'_> {
    fn render(&self, r: &RawRender) -> Result<RenderSettings> {
        let mut s = RenderSettings::default();
        if let Some(v) = &r.width {
            s.width = self.count(v, "render.width", 1, MAX_IMAGE_SIDE)?;
        }
        if let Some(v) = &r.height {
            s.height = self.count(v, "render.height", 1, MAX_IMAGE_SIDE)?;
        }
        if let Some(v) = &r.spp {
            s.spp = self.count(v, "render.spp", 1, MAX_SPP as i64)?;
        }
        if let Some(v) = &r.max_bounces {
            s.max_bounces = self.count(v, "render.max_bounces", 1, MAX_BOUNCES as i64)?;
        }
        if let Some(v) = &r.seed {
            s.seed = self.count(v, "render.seed", 0, u32::MAX as i64)? as u64;
        }
        if let Some(v) = &r.sh_order {
            s.sh_order = match v.get_ref() {
                toml::Value::Integer(l @ 0..=MAX_SH_ORDER_I64) => ShOrder::Fixed(*l as u32),
                toml::Value::String(a) if a == "auto" => ShOrder::Auto,
                _ => {
                    return Err(self.error(
                        &v.span(),
                        "render.sh_order",
                        format!("must be an integer 0..={MAX_SH_ORDER} or \"auto\""),
                    ))
                }
            };
        }
        if let Some(v) = &r.sampler {
            s.sampler = match v.get_ref().as_str() {
                "sobol" => PixelSampler::Sobol,
                "random" => PixelSampler::Random,
                "center" => PixelSampler::Center,
                other => {
                    return Err(self.error(
                        &v.span(),
                        "render.sampler",
                        format!("unknown sampler '{other}' (sobol, random, center)"),
                    ))
                }
            };
        }
        Ok(s)
    }

    fn camera(&self, c: &S<RawCamera>) -> Result<Camera> {
        let (span, c) = (c.span(), c.get_ref());
        let position = self.vec3(
            self.required(&c.position, &span, "camera.position")?,
            "camera.position",
        )?;
        let look_at = self.vec3(
            self.required(&c.look_at, &span, "camera.look_at")?,
            "camera.look_at",
        )?;
        let up = match &c.up {
            Some(v) => self.nonzero(v, "camera.up")?,
            None => Vec3::Y,
        };
        let fov = match &c.fov_y {
            Some(v) => {
                let f = self.finite(v, "camera.fov_y")?;
                if !(f > 0.0 && f < 180.0) {
                    return Err(self.error(
                        &v.span(),
                        "camera.fov_y",
                        format!("must lie in (0, 180) degrees, got {f}"),
                    ));
                }
                f
            }
            None => 40.0,
        };
        Camera::look_at(position, look_at, up, fov).ok_or_else(|| {
            self.error(
                &span,
                "camera.look_at",
                "the view direction must be non-zero and not parallel to `up`",
            )
        })
    }

    fn shape(
        &self,
        s: &S<RawShape>,
        i: usize,
        materials: &[NamedMaterial],
        base: &Path,
    ) -> Result<Shape> {
        let (span, s) = (s.span(), s.get_ref());
        let prefix = format!("shape[{i}]");
        let key = |k: &str| format!("{prefix}.{k}");
        let kind = self.required(&s.kind, &span, &key("type"))?;
        let material_name = self.required(&s.material, &span, &key("material"))?;
        let material = materials
            .iter()
            .position(|m| &m.name == material_name.get_ref())
            .ok_or_else(|| {
                let known: Vec<_> = materials.iter().map(|m| m.name.as_str()).collect();
                self.error(
                    &material_name.span(),
                    &key("material"),
                    format!(
                        "no material named '{}' (known: {})",
                        material_name.get_ref(),
                        known.join(", ")
                    ),
                )
            })?;
        let keys = [
            present("type", &s.kind),
            present("material", &s.material),
            present("center", &s.center),
            present("radius", &s.radius),
            present("corner", &s.corner),
            present("u", &s.u),
            present("v", &s.v),
            present("file", &s.file),
            present("shading", &s.shading),
        ];
        let geometry = match kind.get_ref().as_str() {
            "sphere" => {
                self.only(
                    &prefix,
                    &keys,
                    &["type", "material", "center", "radius"],
                    "a sphere",
                )?;
                let center = self.vec3(
                    self.required(&s.center, &span, &key("center"))?,
                    &key("center"),
                )?;
                let radius_raw = self.required(&s.radius, &span, &key("radius"))?;
                let radius = self.finite(radius_raw, &key("radius"))?;
                if radius <= 0.0 {
                    return Err(self.error(
                        &radius_raw.span(),
                        &key("radius"),
                        format!("must be positive, got {radius}"),
                    ));
                }
                ShapeGeometry::Sphere { center, radius }
            }
            "quad" => {
                self.only(
                    &prefix,
                    &keys,
                    &["type", "material", "corner", "u", "v"],
                    "a quad",
                )?;
                let corner = self.vec3(
                    self.required(&s.corner, &span, &key("corner"))?,
                    &key("corner"),
                )?;
                let u = self.nonzero(self.required(&s.u, &span, &key("u"))?, &key("u"))?;
                let v_raw = self.required(&s.v, &span, &key("v"))?;
                let v = self.nonzero(v_raw, &key("v"))?;
                if u.cross(v).length_squared() == 0.0 {
                    return Err(self.error(
                        &v_raw.span(),
                        &key("v"),
                        "u and v are parallel: the quad has no area",
                    ));
                }
                ShapeGeometry::Quad { corner, u, v }
            }
            "mesh" => {
                self.only(
                    &prefix,
                    &keys,
                    &["type", "material", "file", "shading"],
                    "a mesh",
                )?;
                let file = self.required(&s.file, &span, &key("file"))?;
                let shading = match &s.shading {
                    Some(v) => Shading::parse(v.get_ref()).ok_or_else(|| {
                        self.error(
                            &v.span(),
                            &key("shading"),
                            format!("unknown shading '{}' (flat, gouraud, phong)", v.get_ref()),
                        )
                    })?,
                    None => Shading::Phong,
                };
                let mesh = load_obj(&base.join(file.get_ref()))
                    .map_err(|e| self.error(&file.span(), &key("file"), e))?;
                ShapeGeometry::Mesh {
                    mesh: Arc::new(mesh),
                    shading,
                }
            }
            other => {
                return Err(self.error(
                    &kind.span(),
                    &key("type"),
                    format!("unknown shape type '{other}' (sphere, quad, mesh)"),
                ))
            }
        };
        Ok(Shape { material, geometry })
    }

    fn light(&self, l: &S<RawLight>, i: usize) -> Result<Light> {
        let (span, l) = (l.span(), l.get_ref());
        let prefix = format!("light[{i}]");
        let key = |k: &str| format!("{prefix}.{k}");
        let name_raw = self.required(&l.name, &span, &key("name"))?;
        let name = name_raw.get_ref().clone();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(self.error(&name_raw.span(), &key("name"), format!("'{name}' must be non-empty ASCII letters, digits, '_' or '-' (it names an EXR layer)")));
        }
        let kind_raw = self.required(&l.kind, &span, &key("type"))?;
        let keys = [
            present("name", &l.name),
            present("type", &l.kind),
            present("position", &l.position),
            present("direction", &l.direction),
            present("intensity", &l.intensity),
            present("irradiance", &l.irradiance),
            present("color", &l.color),
            present("attenuation", &l.attenuation),
        ];
        let (kind, scale) = match kind_raw.get_ref().as_str() {
            "point" => {
                self.only(
                    &prefix,
                    &keys,
                    &[
                        "name",
                        "type",
                        "position",
                        "intensity",
                        "color",
                        "attenuation",
                    ],
                    "a point light",
                )?;
                let position = self.vec3(
                    self.required(&l.position, &span, &key("position"))?,
                    &key("position"),
                )?;
                let attenuation = match &l.attenuation {
                    Some(a) => {
                        let att = self.non_negative_vec3(
                            a,
                            &key("attenuation"),
                            "attenuation coefficients",
                        )?;
                        if att == Vec3::ZERO {
                            return Err(self.error(
                                &a.span(),
                                &key("attenuation"),
                                "all-zero attenuation [a0, a1, a2] divides by zero",
                            ));
                        }
                        // At the light (d → 0) the factor is 1/a0: it must not overflow f32.
                        if att.x > 0.0 && (1.0 / att.x).is_infinite() {
                            return Err(self.error(
                                &a.span(),
                                &key("attenuation"),
                                format!(
                                    "a0 = {:e} makes 1/a0 overflow f32; use 0 or at least 1e-38",
                                    att.x
                                ),
                            ));
                        }
                        att.to_array()
                    }
                    None => [0.0, 0.0, 1.0],
                };
                (
                    LightKind::Point {
                        position,
                        attenuation,
                    },
                    &l.intensity,
                )
            }
            "directional" => {
                self.only(
                    &prefix,
                    &keys,
                    &["name", "type", "direction", "irradiance", "color"],
                    "a directional light",
                )?;
                let direction = self.nonzero(
                    self.required(&l.direction, &span, &key("direction"))?,
                    &key("direction"),
                )?;
                (
                    LightKind::Directional {
                        direction: direction.normalize(),
                    },
                    &l.irradiance,
                )
            }
            other => {
                return Err(self.error(
                    &kind_raw.span(),
                    &key("type"),
                    format!("unknown light type '{other}' (point, directional)"),
                ))
            }
        };
        let scale_key = key(kind.scale_key());
        let intensity = self.non_negative(self.required(scale, &span, &scale_key)?, &scale_key)?;
        let color = match &l.color {
            Some(c) => self.color(c, &key("color"))?,
            None => Vec3::ONE,
        };
        Ok(Light {
            name,
            kind,
            intensity,
            color,
        })
    }

    fn ambient(&self, a: &S<RawAmbient>) -> Result<Ambient> {
        let (span, a) = (a.span(), a.get_ref());
        let color = self.color(
            self.required(&a.color, &span, "ambient.color")?,
            "ambient.color",
        )?;
        Ok(Ambient { color })
    }
}
