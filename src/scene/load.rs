//! Raw scene → validated [`Scene`]: every check that can name a file, a line and a key.

use super::check::Check;
use super::raw::{RawCamera, RawRender, RawScene, S};
use super::shape;
use super::{
    check_view_rays, PixelSampler, RenderSettings, Scene, ShOrder, Source, ViewRays, MAX_BOUNCES,
    MAX_SH_ORDER, MAX_SPP, MAX_VIEW_RAYS,
};
use crate::error::Result;
use crate::geometry::Camera;
use crate::light::{Emitter, LightKind};
use glam::Vec3;
use std::path::Path;

const MAX_SH_ORDER_I64: i64 = MAX_SH_ORDER as i64;

/// The largest image side accepted, so that a typo cannot ask for terabytes.
pub const MAX_IMAGE_SIDE: i64 = 1 << 15;

/// Validates the scene `source`; mesh, map and MERL paths are relative to `base`.
pub(super) fn load(source: &Source, base: &Path) -> Result<Scene> {
    let raw: RawScene = source.parse()?;
    let check = Check { source };
    let mut render = match &raw.render {
        Some(r) => check.render(r.get_ref())?,
        None => RenderSettings::default(),
    };
    let mut materials = check.uniquely_named(
        &raw.material,
        "material",
        |m, i| check.material(m, i, base),
        |m| &m.name,
    )?;
    check.resolve_fluorescent(&raw.material, &mut materials)?;
    let mut lights = check.uniquely_named(
        &raw.light,
        "light",
        |l, i| check.light(l, i, base),
        |l| &l.name,
    )?;
    // glTF files first: their materials join the scene's (a [[material]] of the same name
    // replaces the file's), their lights the scene's (renamed where a name is taken).
    let mut shapes = Vec::new();
    let mut notes = Vec::new();
    let mut gltf_camera = None;
    for (i, s) in raw
        .shape
        .iter()
        .enumerate()
        .filter(|(_, s)| shape::is_gltf(s))
    {
        let (g, units, camera) = check.gltf(s, i, base)?;
        let file = s
            .get_ref()
            .file
            .as_ref()
            .map_or(String::new(), |f| f.get_ref().clone());
        notes.extend(super::gltf_import::notes(Path::new(&file), &g, units));
        let remap: Vec<usize> = g
            .materials
            .into_iter()
            .map(
                |m| match materials.iter().position(|own| own.name == m.name) {
                    Some(own) => own,
                    None => {
                        materials.push(m);
                        materials.len() - 1
                    }
                },
            )
            .collect();
        let offset = shapes.len();
        shapes.extend(g.shapes.into_iter().map(|mut shape| {
            shape.material = remap[shape.material];
            shape
        }));
        for mut light in g.lights {
            // An emissive surface's light names its shape: now `offset` further on.
            if let LightKind::Area(Emitter::Mesh(mesh)) = &mut light.kind {
                if let Some(s) = mesh.shape {
                    std::sync::Arc::make_mut(mesh).shape = Some(offset + s);
                }
            }
            let base_name = light.name.clone();
            let mut k = 2;
            while lights.iter().any(|l| l.name == light.name) {
                light.name = format!("{base_name}_{k}");
                k += 1;
            }
            lights.push(light);
        }
        gltf_camera = gltf_camera.or(camera);
    }
    // The file's camera without a [camera]: the image takes its aspect ratio, unless the
    // scene file gives both sides (one side given: the other follows the aspect).
    if let (None, Some((_, aspect))) = (&raw.camera, &gltf_camera) {
        let given =
            |side: fn(&RawRender) -> bool| raw.render.as_ref().is_some_and(|r| side(r.get_ref()));
        (render.width, render.height) = super::gltf_image_size(
            *aspect,
            given(|r| r.width.is_some()).then_some(render.width),
            given(|r| r.height.is_some()).then_some(render.height),
        );
    }
    let camera = match (&raw.camera, gltf_camera) {
        (Some(c), _) => check.camera(c)?,
        (None, Some((camera, _))) => camera,
        (None, None) => {
            return Err(check.error(&(0..0), "camera", "missing required table [camera]"))
        }
    };
    for (i, s) in raw
        .shape
        .iter()
        .enumerate()
        .filter(|(_, s)| !shape::is_gltf(s))
    {
        shapes.push(check.shape(s, i, &materials, base)?);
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
        notes,
    })
}

impl Check<'_> {
    /// Checks every table of an array with `check_one`, in order; an error at the first whose
    /// name (`kind[i].name`) an earlier one already has.
    fn uniquely_named<R, T>(
        &self,
        tables: &[S<R>],
        kind: &str,
        check_one: impl Fn(&S<R>, usize) -> Result<T>,
        name: fn(&T) -> &String,
    ) -> Result<Vec<T>> {
        let mut out: Vec<T> = Vec::new();
        for (i, table) in tables.iter().enumerate() {
            let item = check_one(table, i)?;
            if out.iter().any(|other| name(other) == name(&item)) {
                return Err(self.error(
                    &table.span(),
                    &format!("{kind}[{i}].name"),
                    format!("duplicate {kind} name '{}'", name(&item)),
                ));
            }
            out.push(item);
        }
        Ok(out)
    }

    /// `[render]`: each setting given, checked; the others keep their defaults.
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
        if let Some(v) = &r.view_rays {
            let fixed = v
                .get_ref()
                .as_integer()
                .and_then(|n| u32::try_from(n).ok())
                .and_then(|n| check_view_rays(n).ok());
            s.view_rays = match (v.get_ref(), fixed) {
                (toml::Value::String(a), _) if a == "auto" => ViewRays::Auto,
                (_, Some(n)) => ViewRays::Fixed(n),
                _ => {
                    return Err(self.error(
                        &v.span(),
                        "render.view_rays",
                        format!("must be a power of two 1 … {MAX_VIEW_RAYS} or \"auto\""),
                    ))
                }
            };
        }
        Ok(s)
    }

    /// `[camera]`: position, look-at point, up vector and vertical field of view.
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
}
