//! `[[light]]` tables → [`Light`] and `[ambient]` → [`Ambient`]: a light's name, which keys each
//! type takes, and its scale and colour.

use super::check::{present, Check, Present, Table};
use super::raw::{RawAmbient, RawLight, S};
use crate::error::Result;
use crate::geometry::load_obj;
use crate::light::{Ambient, Cone, EmissiveMesh, Emitter, Light, LightKind, Occlusion};
use glam::Vec3;
use std::path::Path;
use std::sync::Arc;

type LightTable<'a> = Table<'a, RawLight>;

/// The keys present in a light table, for [`Check::only`].
fn keys(l: &RawLight) -> [Option<Present>; 18] {
    [
        present("name", &l.name),
        present("type", &l.kind),
        present("position", &l.position),
        present("direction", &l.direction),
        present("intensity", &l.intensity),
        present("irradiance", &l.irradiance),
        present("color", &l.color),
        present("attenuation", &l.attenuation),
        present("range", &l.range),
        present("inner_cone", &l.inner_cone),
        present("outer_cone", &l.outer_cone),
        present("radiance", &l.radiance),
        present("corner", &l.corner),
        present("u", &l.u),
        present("v", &l.v),
        present("radius", &l.radius),
        present("two_sided", &l.two_sided),
        present("file", &l.file),
    ]
}

impl Check<'_> {
    /// Light `i`: its name, its type's keys, its scale (`intensity` or `irradiance`, by type)
    /// and its colour.
    pub(super) fn light(&self, l: &S<RawLight>, i: usize, base: &Path) -> Result<Light> {
        let t = Table::new(l, format!("light[{i}]"));
        let name = self.light_name(&t)?;
        let kind_raw = self.required(&t.raw.kind, &t.span, &t.key("type"))?;
        let (kind, scale) = match kind_raw.get_ref().as_str() {
            "point" => (self.point_light(&t)?, &t.raw.intensity),
            "directional" => (self.directional_light(&t)?, &t.raw.irradiance),
            "spot" => (self.spot_light(&t)?, &t.raw.intensity),
            "quad" | "disk" | "sphere" => (self.area_light(&t)?, &t.raw.radiance),
            "mesh" => (self.mesh_light(&t, base)?, &t.raw.radiance),
            other => {
                return Err(self.error(
                    &kind_raw.span(),
                    &t.key("type"),
                    format!(
                    "unknown light type '{other}' (point, directional, spot, quad, disk, sphere, mesh)"
                ),
                ))
            }
        };
        let scale_key = t.key(kind.scale_key());
        let intensity =
            self.non_negative(self.required(scale, &t.span, &scale_key)?, &scale_key)?;
        let color = match &t.raw.color {
            Some(c) => self.color(c, &t.key("color"))?,
            None => Vec3::ONE,
        };
        Ok(Light {
            name,
            kind,
            intensity,
            color,
        })
    }

    /// The light's name: non-empty ASCII letters, digits, `_` or `-` (it names an EXR layer).
    fn light_name(&self, t: &LightTable) -> Result<String> {
        let name_raw = self.required(&t.raw.name, &t.span, &t.key("name"))?;
        let name = name_raw.get_ref().clone();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(self.error(&name_raw.span(), &t.key("name"), format!("'{name}' must be non-empty ASCII letters, digits, '_' or '-' (it names an EXR layer)")));
        }
        Ok(name)
    }

    /// `type = "point"`: a position, an attenuation and an optional range.
    fn point_light(&self, t: &LightTable) -> Result<LightKind> {
        let allowed = [
            "name",
            "type",
            "position",
            "intensity",
            "color",
            "attenuation",
            "range",
        ];
        self.only(&t.prefix, &keys(t.raw), &allowed, "a point light")?;
        Ok(LightKind::Point {
            position: self.light_position(t)?,
            attenuation: self.attenuation(t)?,
            range: self.range(t)?,
        })
    }

    /// `type = "spot"`: a point light's keys, a direction, and the cone's half-angles
    /// `inner_cone` (default 0) ≤ `outer_cone` (default 45, above 0) in degrees, at most 90 (as glTF's
    /// `innerConeAngle` and `outerConeAngle`, which are in radians).
    fn spot_light(&self, t: &LightTable) -> Result<LightKind> {
        let allowed = [
            "name",
            "type",
            "position",
            "direction",
            "intensity",
            "color",
            "attenuation",
            "range",
            "inner_cone",
            "outer_cone",
        ];
        self.only(&t.prefix, &keys(t.raw), &allowed, "a spot light")?;
        let direction = self.nonzero(
            self.required(&t.raw.direction, &t.span, &t.key("direction"))?,
            &t.key("direction"),
        )?;
        let angle = |v: &Option<S<f64>>, name: &str, default: f32| -> Result<f32> {
            v.as_ref().map_or(Ok(default), |v| {
                self.non_negative_at_most(v, &t.key(name), 90.0, " degrees")
            })
        };
        let inner = angle(&t.raw.inner_cone, "inner_cone", 0.0)?;
        let outer = angle(&t.raw.outer_cone, "outer_cone", 45.0)?;
        // inner = outer is a hard-edged cone (glTF's ramp is then Δcos = 0.001 wide): what
        // Blender writes for a spot of blend 0.
        if inner > outer {
            return Err(self.error(
                &t.span_of(&t.raw.inner_cone),
                &t.key("inner_cone"),
                format!("must be at most outer_cone ({outer}°), got {inner}°"),
            ));
        }
        if outer == 0.0 {
            return Err(self.error(
                &t.span_of(&t.raw.outer_cone),
                &t.key("outer_cone"),
                "must be above 0 degrees (a cone of no width sends nothing)",
            ));
        }
        Ok(LightKind::Spot {
            position: self.light_position(t)?,
            direction: direction.normalize(),
            attenuation: self.attenuation(t)?,
            range: self.range(t)?,
            cone: Cone::from_degrees(inner, outer),
        })
    }

    fn light_position(&self, t: &LightTable) -> Result<Vec3> {
        self.vec3(
            self.required(&t.raw.position, &t.span, &t.key("position"))?,
            &t.key("position"),
        )
    }

    /// `range` (> 0, finite): glTF's window on the attenuation.
    fn range(&self, t: &LightTable) -> Result<Option<f32>> {
        let Some(r) = &t.raw.range else {
            return Ok(None);
        };
        let range = self.non_negative(r, &t.key("range"))?;
        if range == 0.0 {
            return Err(self.error(&r.span(), &t.key("range"), "must be above 0"));
        }
        Ok(Some(range))
    }

    /// A point light's `attenuation = [a0, a1, a2]` (default `[0, 0, 1]`, the inverse square):
    /// non-negative, not all zero, and 1/a0 finite in f32.
    fn attenuation(&self, t: &LightTable) -> Result<[f32; 3]> {
        let Some(a) = &t.raw.attenuation else {
            return Ok([0.0, 0.0, 1.0]);
        };
        let key = t.key("attenuation");
        let att = self.non_negative_vec3(a, &key, "attenuation coefficients")?;
        if att == Vec3::ZERO {
            return Err(self.error(
                &a.span(),
                &key,
                "all-zero attenuation [a0, a1, a2] divides by zero",
            ));
        }
        // At the light (d → 0) the factor is 1/a0: it must not overflow f32.
        if att.x > 0.0 && (1.0 / att.x).is_infinite() {
            return Err(self.error(
                &a.span(),
                &key,
                format!(
                    "a0 = {:e} makes 1/a0 overflow f32; use 0 or at least 1e-38",
                    att.x
                ),
            ));
        }
        Ok(att.to_array())
    }

    /// `type = "directional"`: a non-zero direction (normalised).
    fn directional_light(&self, t: &LightTable) -> Result<LightKind> {
        let allowed = ["name", "type", "direction", "irradiance", "color"];
        self.only(&t.prefix, &keys(t.raw), &allowed, "a directional light")?;
        let direction = self.nonzero(
            self.required(&t.raw.direction, &t.span, &t.key("direction"))?,
            &t.key("direction"),
        )?;
        Ok(LightKind::Directional {
            direction: direction.normalize(),
        })
    }

    /// `type = "quad" | "disk" | "sphere"`: an emitter's shape (`area.rs`), scaled by
    /// `radiance`. A quad: `corner`, edges `u` and `v` (not parallel), facing u × v; a disk:
    /// `position` (its centre), `direction` (the way it faces) and `radius`; both one-sided
    /// unless `two_sided = true`. A sphere: `position` and `radius`.
    fn area_light(&self, t: &LightTable) -> Result<LightKind> {
        let kind = t.raw.kind.as_ref().map_or("", |k| k.get_ref().as_str());
        let common = ["name", "type", "radiance", "color"];
        let (extra, what): (&[&str], _) = match kind {
            "quad" => (&["corner", "u", "v", "two_sided"], "a quad light"),
            "disk" => (
                &["position", "direction", "radius", "two_sided"],
                "a disk light",
            ),
            _ => (&["position", "radius"], "a sphere light"),
        };
        let allowed: Vec<&str> = common.iter().chain(extra).copied().collect();
        self.only(&t.prefix, &keys(t.raw), &allowed, what)?;
        let two_sided = t.raw.two_sided.as_ref().is_some_and(|b| *b.get_ref());
        let radius = || -> Result<f32> {
            let r = self.required(&t.raw.radius, &t.span, &t.key("radius"))?;
            let radius = self.finite(r, &t.key("radius"))?;
            if radius <= 0.0 {
                return Err(self.error(
                    &r.span(),
                    &t.key("radius"),
                    format!("must be positive, got {radius}"),
                ));
            }
            Ok(radius)
        };
        let emitter = match kind {
            "quad" => {
                let corner = self.vec3(
                    self.required(&t.raw.corner, &t.span, &t.key("corner"))?,
                    &t.key("corner"),
                )?;
                let u =
                    self.nonzero(self.required(&t.raw.u, &t.span, &t.key("u"))?, &t.key("u"))?;
                let v_raw = self.required(&t.raw.v, &t.span, &t.key("v"))?;
                let v = self.nonzero(v_raw, &t.key("v"))?;
                if !u.cross(v).length_squared().is_normal() {
                    return Err(self.error(
                        &v_raw.span(),
                        &t.key("v"),
                        "u and v are parallel (or too small): the quad has no area",
                    ));
                }
                Emitter::Quad {
                    corner,
                    u,
                    v,
                    two_sided,
                }
            }
            "disk" => {
                let normal = self.nonzero(
                    self.required(&t.raw.direction, &t.span, &t.key("direction"))?,
                    &t.key("direction"),
                )?;
                Emitter::Disk {
                    center: self.light_position(t)?,
                    normal: normal.normalize(),
                    radius: radius()?,
                    two_sided,
                }
            }
            _ => Emitter::Sphere {
                center: self.light_position(t)?,
                radius: radius()?,
            },
        };
        Ok(LightKind::Area(emitter))
    }

    /// `type = "mesh"`: the triangles of an OBJ `file` (relative to `base`), each facing by its
    /// winding (one-sided unless `two_sided`), scaled by `radiance`; it reflects nothing.
    fn mesh_light(&self, t: &LightTable, base: &Path) -> Result<LightKind> {
        let allowed = ["name", "type", "file", "radiance", "color", "two_sided"];
        self.only(&t.prefix, &keys(t.raw), &allowed, "a mesh light")?;
        let file = self.required(&t.raw.file, &t.span, &t.key("file"))?;
        let mesh = load_obj(&base.join(file.get_ref()))
            .map_err(|e| self.error(&file.span(), &t.key("file"), e))?;
        let triangles = (0..mesh.triangles.len()).map(|k| mesh.corners(k)).collect();
        let two_sided = t.raw.two_sided.as_ref().is_some_and(|b| *b.get_ref());
        let emitter = EmissiveMesh::new(triangles, two_sided, None).ok_or_else(|| {
            self.error(
                &file.span(),
                &t.key("file"),
                "the mesh has no area to emit from",
            )
        })?;
        Ok(LightKind::Area(Emitter::Mesh(Arc::new(emitter))))
    }

    /// `[ambient]`: its colour.
    pub(super) fn ambient(&self, a: &S<RawAmbient>) -> Result<Ambient> {
        let (span, a) = (a.span(), a.get_ref());
        let color = self.color(
            self.required(&a.color, &span, "ambient.color")?,
            "ambient.color",
        )?;
        let on = a.occlusion.as_ref().is_some_and(|o| *o.get_ref());
        let distance = match &a.occlusion_distance {
            None => f32::INFINITY,
            Some(_) if !on => {
                return Err(self.error(
                    &span,
                    "ambient.occlusion_distance",
                    "needs `occlusion = true`",
                ))
            }
            Some(d) => {
                let distance = self.non_negative(d, "ambient.occlusion_distance")?;
                if distance == 0.0 {
                    return Err(self.error(
                        &d.span(),
                        "ambient.occlusion_distance",
                        "must be above 0",
                    ));
                }
                distance
            }
        };
        Ok(Ambient {
            color,
            occlusion: on.then_some(Occlusion { distance }),
        })
    }
}
