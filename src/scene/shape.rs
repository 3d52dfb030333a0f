//! `[[shape]]` tables → [`Shape`]: the material a shape names and which keys each type takes.

use super::check::{present, Check, Present, Table};
use super::gltf_import::{import as import_gltf, pick_camera, GltfScene, PickedCamera, Units};
use super::raw::{RawShape, S};
use crate::error::Result;
use crate::geometry::{load_obj, Shading, Shape, ShapeGeometry};
use crate::material::NamedMaterial;
use std::path::Path;
use std::sync::Arc;

type ShapeTable<'a> = Table<'a, RawShape>;

/// The keys present in a shape table, for [`Check::only`].
fn keys(s: &RawShape) -> [Option<Present>; 11] {
    [
        present("type", &s.kind),
        present("material", &s.material),
        present("center", &s.center),
        present("radius", &s.radius),
        present("corner", &s.corner),
        present("u", &s.u),
        present("v", &s.v),
        present("file", &s.file),
        present("shading", &s.shading),
        present("camera", &s.camera),
        present("units", &s.units),
    ]
}

/// Whether a shape table is `type = "gltf"` (imported whole, before the other shapes).
pub(super) fn is_gltf(s: &S<RawShape>) -> bool {
    s.get_ref()
        .kind
        .as_ref()
        .is_some_and(|k| k.get_ref() == "gltf")
}

impl Check<'_> {
    /// Shape `i`: its type, its material (by name, among `materials`) and its geometry; mesh
    /// files are relative to `base`.
    pub(super) fn shape(
        &self,
        s: &S<RawShape>,
        i: usize,
        materials: &[NamedMaterial],
        base: &Path,
    ) -> Result<Shape> {
        let t = Table::new(s, format!("shape[{i}]"));
        let kind = self.required(&t.raw.kind, &t.span, &t.key("type"))?;
        let material = self.shape_material(&t, materials)?;
        let geometry = match kind.get_ref().as_str() {
            "sphere" => self.sphere(&t)?,
            "quad" => self.quad(&t)?,
            "mesh" => self.mesh(&t, base)?,
            other => {
                return Err(self.error(
                    &kind.span(),
                    &t.key("type"),
                    format!("unknown shape type '{other}' (sphere, quad, mesh, gltf)"),
                ))
            }
        };
        Ok(Shape { material, geometry })
    }

    /// The index of the material the shape names; an error listing the known names.
    fn shape_material(&self, t: &ShapeTable, materials: &[NamedMaterial]) -> Result<usize> {
        let name = self.required(&t.raw.material, &t.span, &t.key("material"))?;
        materials
            .iter()
            .position(|m| &m.name == name.get_ref())
            .ok_or_else(|| {
                let known: Vec<_> = materials.iter().map(|m| m.name.as_str()).collect();
                self.error(
                    &name.span(),
                    &t.key("material"),
                    format!(
                        "no material named '{}' (known: {})",
                        name.get_ref(),
                        known.join(", ")
                    ),
                )
            })
    }

    /// `type = "gltf"`: the file (relative to `base`), its light units (`units`, default
    /// photometric) and, if the table names one, its camera; with the camera's aspect ratio.
    pub(super) fn gltf(
        &self,
        s: &S<RawShape>,
        i: usize,
        base: &Path,
    ) -> Result<(GltfScene, Units, Option<PickedCamera>)> {
        let t = Table::new(s, format!("shape[{i}]"));
        let allowed = ["type", "file", "camera", "units"];
        self.only(&t.prefix, &keys(t.raw), &allowed, "a glTF shape (its materials come from the file; override them by name with [[material]])")?;
        let file = self.required(&t.raw.file, &t.span, &t.key("file"))?;
        let units = match &t.raw.units {
            None => Units::Photometric,
            Some(u) => Units::parse(u.get_ref()).ok_or_else(|| {
                self.error(
                    &u.span(),
                    &t.key("units"),
                    format!("unknown units '{}' (photometric, raw)", u.get_ref()),
                )
            })?,
        };
        let g = import_gltf(&base.join(file.get_ref()), units)
            .map_err(|e| self.error(&file.span(), &t.key("file"), e.to_string()))?;
        let camera = match &t.raw.camera {
            Some(name) => Some(pick_camera(&g, Some(name.get_ref())).map_err(|m| {
                self.error(
                    &name.span(),
                    &t.key("camera"),
                    format!("{}: {m}", file.get_ref()),
                )
            })?),
            None => pick_camera(&g, None).ok(),
        };
        Ok((g, units, camera))
    }

    /// `type = "sphere"`: a centre and a positive radius.
    fn sphere(&self, t: &ShapeTable) -> Result<ShapeGeometry> {
        let s = t.raw;
        let allowed = ["type", "material", "center", "radius"];
        self.only(&t.prefix, &keys(s), &allowed, "a sphere")?;
        let center = self.vec3(
            self.required(&s.center, &t.span, &t.key("center"))?,
            &t.key("center"),
        )?;
        let radius_raw = self.required(&s.radius, &t.span, &t.key("radius"))?;
        let radius = self.finite(radius_raw, &t.key("radius"))?;
        if radius <= 0.0 {
            return Err(self.error(
                &radius_raw.span(),
                &t.key("radius"),
                format!("must be positive, got {radius}"),
            ));
        }
        Ok(ShapeGeometry::Sphere { center, radius })
    }

    /// `type = "quad"`: a corner and two edges `u`, `v` that span an area.
    fn quad(&self, t: &ShapeTable) -> Result<ShapeGeometry> {
        let s = t.raw;
        let allowed = ["type", "material", "corner", "u", "v"];
        self.only(&t.prefix, &keys(s), &allowed, "a quad")?;
        let corner = self.vec3(
            self.required(&s.corner, &t.span, &t.key("corner"))?,
            &t.key("corner"),
        )?;
        let u = self.nonzero(self.required(&s.u, &t.span, &t.key("u"))?, &t.key("u"))?;
        let v_raw = self.required(&s.v, &t.span, &t.key("v"))?;
        let v = self.nonzero(v_raw, &t.key("v"))?;
        if u.cross(v).length_squared() == 0.0 {
            return Err(self.error(
                &v_raw.span(),
                &t.key("v"),
                "u and v are parallel: the quad has no area",
            ));
        }
        Ok(ShapeGeometry::Quad { corner, u, v })
    }

    /// `type = "mesh"`: an OBJ file (relative to `base`) and its shading mode.
    fn mesh(&self, t: &ShapeTable, base: &Path) -> Result<ShapeGeometry> {
        let s = t.raw;
        let allowed = ["type", "material", "file", "shading"];
        self.only(&t.prefix, &keys(s), &allowed, "a mesh")?;
        let file = self.required(&s.file, &t.span, &t.key("file"))?;
        let shading = match &s.shading {
            Some(v) => Shading::parse(v.get_ref()).ok_or_else(|| {
                self.error(
                    &v.span(),
                    &t.key("shading"),
                    format!("unknown shading '{}' (flat, gouraud, phong)", v.get_ref()),
                )
            })?,
            None => Shading::Phong,
        };
        let mesh = load_obj(&base.join(file.get_ref()))
            .map_err(|e| self.error(&file.span(), &t.key("file"), e))?;
        Ok(ShapeGeometry::Mesh {
            mesh: Arc::new(mesh),
            shading,
        })
    }
}
