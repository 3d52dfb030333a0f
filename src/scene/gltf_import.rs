//! glTF 2.0 scenes (`.gltf` or `.glb`, through the `gltf` crate): the default scene's meshes
//! with their world transforms, its cameras, its `KHR_lights_punctual` lights and its
//! materials' `pbrMetallicRoughness` factors.
//!
//! - **Meshes**: indexed or not, triangles only (another primitive mode is an error naming the
//!   mesh); positions by the node's world matrix, normals by its inverse transpose; a negative
//!   determinant flips the winding. With normals the mesh is Phong-shaded, without flat (as the
//!   specification asks). `TEXCOORD_0` is read for the textures. A material's normal map goes
//!   with the mesh, in the frame of its `TANGENT`s or, without them (or without normals, as
//!   the specification asks), of MikkTSpace tangents.
//! - **Cameras**: perspective (`yfov`, `aspectRatio`), looking down the node's −z with +y up.
//! - **Lights**: point, spot, directional. `units = "photometric"` (default) reads candela
//!   (point, spot) and lux (directional) and divides by 683 lm/W into W/sr and W/m²; `"raw"`
//!   takes the numbers as they are. `range` is the specification's window. A light's name is
//!   its node's (or the light's) name made a layer name (`[A-Za-z0-9_-]`, other characters `_`),
//!   made unique with `_2`, `_3`, ….
//! - **Materials**: `pbrMetallicRoughness` → [`metallic_roughness`], the specification's
//!   reference model (`gltf_pbr`), with the base colour, metallic–roughness and normal textures
//!   on `TEXCOORD_0`, each with its sampler and `KHR_texture_transform`. An emissive material
//!   makes each of its primitives a mesh light (`emission`). The occlusion and emissive
//!   textures and alpha are ignored, each with a note.
//!   `doubleSided` needs nothing: every surface is two-sided.
//! - **Extensions**: those of [`READ_EXTENSIONS`] are read; any other extension the file
//!   *requires* is an error, any other it uses is listed by [`GltfScene::ignored`].

use crate::error::{Error, Result};
use crate::geometry::{
    mikktspace_tangents, Camera, NormalMap, Shading, Shape, ShapeGeometry, TriangleMesh,
};
use crate::image::texture::{Filter, Texture, Wrap};
use crate::light::{Cone, EmissiveMesh, Emitter, Light, LightKind};
use crate::material::{metallic_roughness, Material, NamedMaterial, PbrMaps};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use std::path::Path;
use std::sync::Arc;

/// Lumens per watt: glTF's photometric units to the engine's radiometric ones.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// The extensions the importer reads.
pub const READ_EXTENSIONS: [&str; 3] = [
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
];

/// How light intensities in the file are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// candela and lux, divided by 683 lm/W.
    Photometric,
    /// the numbers as they are, as W/sr and W/m².
    Raw,
}

impl Units {
    pub fn parse(name: &str) -> Option<Units> {
        match name {
            "photometric" => Some(Units::Photometric),
            "raw" => Some(Units::Raw),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Units::Photometric => "photometric",
            Units::Raw => "raw",
        }
    }
}

/// What a glTF file holds, in the engine's terms. `shapes[i].material` indexes `materials`.
#[derive(Clone, Debug)]
pub struct GltfScene {
    pub shapes: Vec<Shape>,
    pub materials: Vec<NamedMaterial>,
    pub lights: Vec<Light>,
    /// The cameras in node order, by node (or camera) name, with their aspect ratio if given.
    pub cameras: Vec<(String, Camera, Option<f32>)>,
    /// Extensions the file uses that are not read, and parts ignored (textures, emission).
    pub ignored: Vec<String>,
}

/// Reads `path` (`.gltf` with its buffers beside it or embedded, or `.glb`).
pub fn import(path: &Path, units: Units) -> Result<GltfScene> {
    let bytes = crate::io::read_input(path, "glTF file", crate::io::BINARY_CAP)?;
    let fail = |m: String| Error::file(path, m);
    precheck(&bytes).map_err(|m| fail(format!("not a valid glTF file: {m}")))?;
    let gltf =
        gltf::Gltf::from_slice(&bytes).map_err(|e| fail(format!("not a valid glTF file: {e}")))?;
    for ext in gltf.extensions_required() {
        if !READ_EXTENSIONS.contains(&ext) {
            return Err(fail(format!(
                "requires the extension {ext}, which relight does not read (it reads {})",
                READ_EXTENSIONS.join(", ")
            )));
        }
    }
    let mut ignored: Vec<String> = gltf
        .extensions_used()
        .filter(|e| !READ_EXTENSIONS.contains(e))
        .map(|e| format!("extension {e}"))
        .collect();
    let declared: u64 = gltf.buffers().map(|b| b.length() as u64).sum();
    crate::io::check_budget(&path.display().to_string(), "its buffers", declared as u128)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = gltf::import_buffers(&gltf.document, Some(base), gltf.blob.clone())
        .map_err(|e| fail(format!("cannot read a buffer: {e}")))?;
    let document = &gltf.document;
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .ok_or_else(|| fail("holds no scene".into()))?;
    let mut out = GltfScene {
        shapes: Vec::new(),
        materials: Vec::new(),
        lights: Vec::new(),
        cameras: Vec::new(),
        ignored: Vec::new(),
    };
    let images = match document.images().len() {
        0 => Vec::new(),
        _ => gltf::import_images(document, Some(base), &buffers)
            .map_err(|e| fail(format!("cannot read an image: {e}")))?,
    };
    let mut walk = Walk {
        images: &images,
        buffers: &buffers,
        units,
        out: &mut out,
        material_of: vec![None; document.materials().len() + 1],
        normal_map_of: vec![None; document.materials().len() + 1],
        on_path: vec![false; document.nodes().len()],
        visits: 0,
    };
    for node in scene.nodes() {
        walk.node(&node, Mat4::IDENTITY).map_err(fail)?;
    }
    out.ignored.append(&mut ignored);
    out.ignored.sort();
    out.ignored.dedup();
    Ok(out)
}

/// The references that gltf 1.4.1 follows without a bounds check while it validates or reads
/// a document (found by fuzzing: each panicked): a primitive's attribute accessors, and an
/// image's buffer view (which must come with a MIME type) or URI.
fn precheck(bytes: &[u8]) -> std::result::Result<(), String> {
    let json = if bytes.starts_with(b"glTF") {
        gltf::binary::Glb::from_slice(bytes)
            .map_err(|e| e.to_string())?
            .json
    } else {
        std::borrow::Cow::Borrowed(bytes)
    };
    let root = gltf::json::Root::from_slice(&json).map_err(|e| e.to_string())?;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for index in primitive.attributes.values() {
                if index.value() >= root.accessors.len() {
                    return Err(format!(
                        "meshes[{m}].primitives[{p}]: accessor {} does not exist",
                        index.value()
                    ));
                }
            }
        }
    }
    for (i, image) in root.images.iter().enumerate() {
        match (&image.buffer_view, &image.mime_type, &image.uri) {
            (Some(view), Some(_), _) if view.value() < root.buffer_views.len() => {}
            (Some(_), Some(_), _) => {
                return Err(format!("images[{i}]: its buffer view does not exist"))
            }
            (Some(_), None, _) => {
                return Err(format!("images[{i}]: a buffer view needs a mimeType"))
            }
            (None, _, Some(_)) => {}
            (None, _, None) => {
                return Err(format!("images[{i}]: has neither a uri nor a bufferView"))
            }
        }
    }
    Ok(())
}

/// The traversal: a node's world matrix is its parent's times its own.
struct Walk<'a> {
    buffers: &'a [gltf::buffer::Data],
    units: Units,
    out: &'a mut GltfScene,
    /// The engine material of each glTF material (the last slot: glTF's default material).
    material_of: Vec<Option<usize>>,
    /// Each glTF material's normal map, read with the material.
    normal_map_of: Vec<Option<NormalMap>>,
    images: &'a [gltf::image::Data],
    /// Which nodes are on the path from the root to the node being visited.
    on_path: Vec<bool>,
    visits: usize,
}

/// The most node visits a file may take (a forest visits each node once).
const MAX_NODE_VISITS: usize = 1 << 20;

impl Walk<'_> {
    fn node(&mut self, node: &gltf::Node, parent: Mat4) -> std::result::Result<(), String> {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(format!(
                "node {} has a non-finite transform",
                describe(node)
            ));
        }
        if let Some(mesh) = node.mesh() {
            self.mesh(&mesh, world)?;
        }
        if let Some(camera) = node.camera() {
            self.camera(node, &camera, world)?;
        }
        if let Some(light) = node.light() {
            self.light(node, &light, world)?;
        }
        // A node graph must be a forest: a node on its own path is a cycle (which would
        // recurse forever), and a node reached many times over (shared children, invalid in
        // glTF) could multiply the meshes without bound.
        self.visits += 1;
        if self.visits > MAX_NODE_VISITS {
            return Err(format!("the node graph reaches more than {MAX_NODE_VISITS} nodes (nodes shared between parents?)"));
        }
        if std::mem::replace(&mut self.on_path[node.index()], true) {
            return Err(format!(
                "node {} is its own ancestor (the node graph has a cycle)",
                describe(node)
            ));
        }
        for child in node.children() {
            self.node(&child, world)?;
        }
        self.on_path[node.index()] = false;
        Ok(())
    }

    fn mesh(&mut self, mesh: &gltf::Mesh, world: Mat4) -> std::result::Result<(), String> {
        let name = mesh
            .name()
            .map_or(format!("#{}", mesh.index()), |n| format!("'{n}'"));
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        let flip = Mat3::from_mat4(world).determinant() < 0.0;
        for (p, primitive) in mesh.primitives().enumerate() {
            let what = format!("mesh {name} primitive {p}");
            if primitive.mode() != gltf::mesh::Mode::Triangles {
                return Err(format!(
                    "{what}: mode {:?} is not supported (only triangles)",
                    primitive.mode()
                ));
            }
            use gltf::accessor::{DataType, Dimensions};
            use gltf::mesh::Semantic;
            let position = primitive
                .get(&Semantic::Positions)
                .ok_or_else(|| format!("{what}: has no POSITION attribute"))?;
            self.check_accessor(
                &position,
                Dimensions::Vec3,
                &[DataType::F32],
                &format!("{what}: POSITION"),
            )?;
            if let Some(normal) = primitive.get(&Semantic::Normals) {
                self.check_accessor(
                    &normal,
                    Dimensions::Vec3,
                    &[DataType::F32],
                    &format!("{what}: NORMAL"),
                )?;
            }
            if let Some(tangent) = primitive.get(&Semantic::Tangents) {
                self.check_accessor(
                    &tangent,
                    Dimensions::Vec4,
                    &[DataType::F32],
                    &format!("{what}: TANGENT"),
                )?;
            }
            if let Some(uv) = primitive.get(&Semantic::TexCoords(0)) {
                let types = [DataType::F32, DataType::U8, DataType::U16];
                self.check_accessor(
                    &uv,
                    Dimensions::Vec2,
                    &types,
                    &format!("{what}: TEXCOORD_0"),
                )?;
            }
            if let Some(indices) = primitive.indices() {
                let types = [DataType::U8, DataType::U16, DataType::U32];
                self.check_accessor(
                    &indices,
                    Dimensions::Scalar,
                    &types,
                    &format!("{what}: indices"),
                )?;
            }
            let reader = primitive.reader(|b| self.buffers.get(b.index()).map(|d| &d.0[..]));
            // As stored (object space): MikkTSpace works there, as in the tools that bake maps.
            let object_positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| {
                    format!("{what}: has no POSITION attribute (or its buffer is missing)")
                })?
                .map(Vec3::from_array)
                .collect();
            let object_normals: Option<Vec<Vec3>> = reader
                .read_normals()
                .map(|n| n.map(Vec3::from_array).collect());
            let positions: Vec<Vec3> = object_positions
                .iter()
                .map(|&p| world.transform_point3(p))
                .collect();
            let normals: Option<Vec<Vec3>> = object_normals
                .as_ref()
                .map(|n| n.iter().map(|&n| normal_matrix * n).collect());
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..positions.len() as u32).collect(),
            };
            if indices.len() % 3 != 0 {
                return Err(format!(
                    "{what}: {} indices is not a whole number of triangles",
                    indices.len()
                ));
            }
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(format!(
                    "{what}: index {bad} is past its {} vertices",
                    positions.len()
                ));
            }
            if normals.as_ref().is_some_and(|n| n.len() != positions.len()) {
                return Err(format!("{what}: NORMAL and POSITION differ in length"));
            }
            let triangles: Vec<[u32; 3]> = indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect();
            let uvs: Vec<Vec2> = reader
                .read_tex_coords(0)
                .map(|t| t.into_f32().map(Vec2::from_array).collect())
                .unwrap_or_default();
            if !uvs.is_empty() && uvs.len() != positions.len() {
                return Err(format!("{what}: TEXCOORD_0 and POSITION differ in length"));
            }
            let shading = if normals.is_some() {
                Shading::Phong
            } else {
                Shading::Flat
            };
            let (material, mut normal_map) = self.material(primitive.material())?;
            let mut tangents = Vec::new();
            if normal_map.is_some() && uvs.is_empty() {
                self.out.ignored.push(format!(
                    "{what}: its material's normalTexture (the mesh has no TEXCOORD_0)"
                ));
                normal_map = None;
            }
            if normal_map.is_some() {
                // The file's tangents count only with its normals (glTF 2.0 §3.7.2.1).
                let given: Option<Vec<Vec4>> = match &object_normals {
                    Some(_) => reader
                        .read_tangents()
                        .map(|t| t.map(Vec4::from_array).collect()),
                    None => None,
                };
                let corners = match given {
                    Some(t) if t.len() != positions.len() => {
                        return Err(format!("{what}: TANGENT and POSITION differ in length"))
                    }
                    Some(t) => triangles
                        .iter()
                        .map(|tri| tri.map(|i| t[i as usize]))
                        .collect(),
                    None => mikktspace_tangents(
                        &object_positions,
                        object_normals.as_deref().unwrap_or(&[]),
                        &uvs,
                        &triangles,
                    ),
                };
                tangents = world_tangents(corners, Mat3::from_mat4(world), flip);
            }
            let triangles = triangles
                .into_iter()
                .map(|t| if flip { [t[0], t[2], t[1]] } else { t })
                .collect();
            let mesh = Arc::new(TriangleMesh {
                uvs,
                normal_map,
                tangents,
                ..TriangleMesh::new(positions, normals, triangles)
            });
            self.emission(&primitive.material(), &mesh, &what);
            self.out.shapes.push(Shape {
                material,
                geometry: ShapeGeometry::Mesh { mesh, shading },
            });
        }
        Ok(())
    }

    /// An accessor the importer reads: of `dimensions` and one of `types`, not sparse, and
    /// inside its buffer view and buffer (the reader would otherwise read it as the type it
    /// wants, or stop short).
    fn check_accessor(
        &self,
        accessor: &gltf::Accessor,
        dimensions: gltf::accessor::Dimensions,
        types: &[gltf::accessor::DataType],
        what: &str,
    ) -> std::result::Result<(), String> {
        if accessor.dimensions() != dimensions || !types.contains(&accessor.data_type()) {
            return Err(format!(
                "{what} is a {:?} of {:?}, not a {dimensions:?} of {}",
                accessor.dimensions(),
                accessor.data_type(),
                types
                    .iter()
                    .map(|t| format!("{t:?}"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ));
        }
        if accessor.sparse().is_some() {
            return Err(format!("{what} is a sparse accessor (not read)"));
        }
        let view = accessor
            .view()
            .ok_or_else(|| format!("{what} has no buffer view"))?;
        let element = accessor.size();
        let stride = view.stride().unwrap_or(element);
        let needed = match accessor.count() {
            0 => 0,
            n => accessor.offset() + stride * (n - 1) + element,
        };
        let data = self
            .buffers
            .get(view.buffer().index())
            .map_or(0, |d| d.0.len());
        if needed > view.length() || view.offset() + view.length() > data {
            return Err(format!(
                "{what}: {} elements need {needed} bytes of a {}-byte buffer view (buffer {} of {data} bytes)",
                accessor.count(),
                view.length(),
                view.buffer().index()
            ));
        }
        Ok(())
    }

    /// The engine material of a glTF material, made once, and its normal map.
    fn material(
        &mut self,
        material: gltf::Material,
    ) -> std::result::Result<(usize, Option<NormalMap>), String> {
        let slot = material.index().unwrap_or(self.material_of.len() - 1);
        if let Some(i) = self.material_of[slot] {
            return Ok((i, self.normal_map_of[slot].clone()));
        }
        let name = material
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| match material.index() {
                Some(i) => format!("material_{i}"),
                None => "default".to_string(),
            });
        let (model, maps, normal_map, notes) =
            pbr(&material, self.images).map_err(|m| format!("material '{name}': {m}"))?;
        for note in notes {
            self.out.ignored.push(format!("material '{name}': {note}"));
        }
        self.out.materials.push(NamedMaterial { name, model, maps });
        self.material_of[slot] = Some(self.out.materials.len() - 1);
        self.normal_map_of[slot] = normal_map.clone();
        Ok((self.out.materials.len() - 1, normal_map))
    }

    fn camera(
        &mut self,
        node: &gltf::Node,
        camera: &gltf::Camera,
        world: Mat4,
    ) -> std::result::Result<(), String> {
        let gltf::camera::Projection::Perspective(p) = camera.projection() else {
            return Err(format!(
                "camera of node {} is orthographic (only perspective cameras are read)",
                describe(node)
            ));
        };
        let position = world.transform_point3(Vec3::ZERO);
        let forward = world.transform_vector3(-Vec3::Z);
        let up = world.transform_vector3(Vec3::Y);
        let fov = p.yfov().to_degrees();
        if !(fov > 0.0 && fov < 180.0) {
            return Err(format!(
                "camera of node {}: yfov {} is not in (0, π)",
                describe(node),
                p.yfov()
            ));
        }
        let camera_model =
            Camera::look_at(position, position + forward, up, fov).ok_or_else(|| {
                format!(
                    "camera of node {}: its transform has no view direction",
                    describe(node)
                )
            })?;
        let name = node
            .name()
            .or(camera.name())
            .map_or(format!("camera_{}", self.out.cameras.len()), str::to_string);
        self.out
            .cameras
            .push((name, camera_model, p.aspect_ratio()));
        Ok(())
    }

    fn light(
        &mut self,
        node: &gltf::Node,
        light: &gltf::khr_lights_punctual::Light,
        world: Mat4,
    ) -> std::result::Result<(), String> {
        use gltf::khr_lights_punctual::Kind;
        let what = format!("light of node {}", describe(node));
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world
            .transform_vector3(-Vec3::Z)
            .try_normalize()
            .ok_or_else(|| format!("{what}: its transform has no direction"))?;
        let intensity = match self.units {
            Units::Photometric => light.intensity() / LUMENS_PER_WATT,
            Units::Raw => light.intensity(),
        };
        if !(intensity.is_finite() && intensity >= 0.0) {
            return Err(format!(
                "{what}: intensity {} is not a finite number ≥ 0",
                light.intensity()
            ));
        }
        let range = match light.range() {
            Some(r) if !(r.is_finite() && r > 0.0) => {
                return Err(format!("{what}: range {r} is not above 0"))
            }
            r => r,
        };
        let kind = match light.kind() {
            Kind::Point => LightKind::Point {
                position,
                attenuation: [0.0, 0.0, 1.0],
                range,
            },
            Kind::Directional => LightKind::Directional { direction },
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let (inner, outer) = (inner_cone_angle.to_degrees(), outer_cone_angle.to_degrees());
                // The specification asks inner < outer; Blender writes inner = outer for a spot
                // of blend 0: a hard edge, read as one (the ramp's Δcos is then 0.001).
                if !(0.0 <= inner && inner <= outer && 0.0 < outer && outer <= 90.0 + 1e-4) {
                    return Err(format!("{what}: cone angles {inner_cone_angle} and {outer_cone_angle} are not 0 ≤ inner ≤ outer ≤ π/2 with outer > 0"));
                }
                LightKind::Spot {
                    position,
                    direction,
                    attenuation: [0.0, 0.0, 1.0],
                    range,
                    cone: Cone::from_degrees(inner, outer.min(90.0)),
                }
            }
        };
        let color = Vec3::from_array(light.color());
        if !(color.is_finite() && color.min_element() >= 0.0) {
            return Err(format!("{what}: colour {color} is not RGB ≥ 0"));
        }
        let name = self.unique_light_name(node.name().or(light.name()));
        self.out.lights.push(Light {
            name,
            kind,
            intensity,
            color,
        });
        Ok(())
    }

    /// An emissive material's primitive (about to be the next shape) as a mesh light: radiance
    /// `emissiveFactor × KHR_materials_emissive_strength` W/m²/sr (its largest channel the
    /// light's radiance, the factor over it its colour), one-sided unless `doubleSided`, named
    /// after the material.
    fn emission(&mut self, material: &gltf::Material, mesh: &TriangleMesh, what: &str) {
        let factor = Vec3::from_array(material.emissive_factor())
            * material.emissive_strength().unwrap_or(1.0);
        let radiance = factor.max_element();
        if !(radiance > 0.0 && radiance.is_finite()) || factor.min_element() < 0.0 {
            return;
        }
        let triangles = (0..mesh.triangles.len()).map(|t| mesh.corners(t)).collect();
        let shape = self.out.shapes.len();
        let Some(emitter) = EmissiveMesh::new(triangles, material.double_sided(), Some(shape))
        else {
            self.out
                .ignored
                .push(format!("{what}: its emission (the mesh has no area)"));
            return;
        };
        let name = self.unique_light_name(Some(material.name().unwrap_or("emission")));
        self.out.lights.push(Light {
            name,
            kind: LightKind::Area(Emitter::Mesh(Arc::new(emitter))),
            intensity: radiance,
            color: factor / radiance,
        });
    }

    /// `name` made a valid layer name, unique among the lights so far.
    fn unique_light_name(&self, name: Option<&str>) -> String {
        let base: String = match name {
            Some(n) if !n.is_empty() => n
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect(),
            _ => format!("light_{}", self.out.lights.len()),
        };
        let taken = |n: &str| self.out.lights.iter().any(|l| l.name == n);
        if !taken(&base) {
            return base;
        }
        (2..)
            .map(|k| format!("{base}_{k}"))
            .find(|n| !taken(n))
            .expect("a free name")
    }
}

/// A camera of a glTF file and its aspect ratio, if the file gives one.
pub(super) type PickedCamera = (Camera, Option<f32>);

/// The camera named `name` (the first without a name), and its aspect ratio if the file gives one.
pub(super) fn pick_camera(
    g: &GltfScene,
    name: Option<&str>,
) -> std::result::Result<(Camera, Option<f32>), String> {
    let names = || {
        g.cameras
            .iter()
            .map(|c| c.0.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match name {
        None => g.cameras.first().map(|c| (c.1, c.2)).ok_or_else(|| {
            "has no camera: add a [camera] table in a scene file that references it".to_string()
        }),
        Some(n) => g
            .cameras
            .iter()
            .find(|c| c.0 == n)
            .map(|c| (c.1, c.2))
            .ok_or_else(|| {
                format!(
                    "has no camera named '{n}' (cameras: {})",
                    if g.cameras.is_empty() {
                        "none".into()
                    } else {
                        names()
                    }
                )
            }),
    }
}

/// What `relight info` says of an imported file: its units and what was ignored.
pub(super) fn notes(path: &Path, g: &GltfScene, units: Units) -> Vec<String> {
    let mut notes = vec![format!(
        "glTF {}: {} mesh primitives, {} materials, {} lights, {} cameras; light units {} ({})",
        path.display(),
        g.shapes.len(),
        g.materials.len(),
        g.lights.len(),
        g.cameras.len(),
        units.name(),
        match units {
            Units::Photometric => "candela and lux ÷ 683 lm/W",
            Units::Raw => "the file's numbers as W/sr and W/m²",
        }
    )];
    notes.extend(
        g.ignored
            .iter()
            .map(|i| format!("glTF {}: ignored: {i}", path.display())),
    );
    notes
}

/// Corner tangents from the file's space to the world: the direction by the node's matrix
/// `linear` (tangents are surface vectors, like edges), the bitangent's sign flipped with a
/// mirroring matrix (the normal and tangent keep their meaning, their cross product turns),
/// and corners 1 and 2 swapped where the winding is (`flip`).
fn world_tangents(corners: Vec<[Vec4; 3]>, linear: Mat3, flip: bool) -> Vec<[Vec4; 3]> {
    let sign = if flip { -1.0 } else { 1.0 };
    corners
        .into_iter()
        .map(|c| {
            let c = c.map(|t| (linear * t.truncate()).extend(t.w * sign));
            if flip {
                [c[0], c[2], c[1]]
            } else {
                c
            }
        })
        .collect()
}

/// A node, for messages: its name or index.
fn describe(node: &gltf::Node) -> String {
    node.name()
        .map_or(format!("#{}", node.index()), |n| format!("'{n}'"))
}

/// `pbrMetallicRoughness` as glTF's reference model ([`metallic_roughness`]), with its base
/// colour and metallic–roughness textures if it has them, its normal map, and what of the
/// material is not modelled. A malformed `KHR_texture_transform` is the error.
#[allow(clippy::type_complexity)]
fn pbr(
    material: &gltf::Material,
    images: &[gltf::image::Data],
) -> std::result::Result<(Material, Option<PbrMaps>, Option<NormalMap>, Vec<String>), String> {
    let pbr = material.pbr_metallic_roughness();
    let [r, g, b, _alpha] = pbr.base_color_factor();
    let factor = Vec3::new(r, g, b);
    let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
    let roughness = pbr.roughness_factor();
    let mut notes = Vec::new();
    let mut read = |name: &str, slot: Option<Slot>, srgb: bool| -> std::result::Result<_, String> {
        let Some(slot) = slot else { return Ok(None) };
        let transform = slot
            .transform
            .map(|v| texture_transform(&v).map_err(|m| format!("{name}: {m}")))
            .transpose()?;
        let tex_coord = transform.and_then(|t| t.3).unwrap_or(slot.tex_coord);
        if tex_coord != 0 {
            notes.push(format!(
                "{name} on TEXCOORD_{tex_coord} (only TEXCOORD_0 is read)"
            ));
            return Ok(None);
        }
        let Some(texture) = texture(&slot.texture, images, srgb) else {
            notes.push(format!("{name} (its image is not 8-bit RGB or RGBA)"));
            return Ok(None);
        };
        Ok(Some(Arc::new(match transform {
            Some((offset, rotation, scale, _)) => {
                texture.with_uv_transform(offset, rotation, scale)
            }
            None => texture,
        })))
    };
    let base_color = read(
        "baseColorTexture",
        pbr.base_color_texture().map(Slot::of),
        true,
    )?;
    let metallic_roughness_map = read(
        "metallicRoughnessTexture",
        pbr.metallic_roughness_texture().map(Slot::of),
        false,
    )?;
    let normal = material.normal_texture();
    let normal_map = read(
        "normalTexture",
        normal.as_ref().map(|n| Slot {
            texture: n.texture(),
            tex_coord: n.tex_coord(),
            transform: n.extension_value(TEXTURE_TRANSFORM).cloned(),
        }),
        false,
    )?
    .map(|texture| NormalMap {
        texture,
        scale: normal.as_ref().map_or(1.0, |n| n.scale()),
    });
    if let Some(scale) = normal_map
        .as_ref()
        .map(|m| m.scale)
        .filter(|s| !s.is_finite())
    {
        return Err(format!("normalTexture: scale {scale} is not finite"));
    }
    for (texture, present) in [
        ("occlusionTexture", material.occlusion_texture().is_some()),
        ("emissiveTexture", material.emissive_texture().is_some()),
    ] {
        if present {
            notes.push(format!("{texture} (not modelled)"));
        }
    }
    let maps = (base_color.is_some() || metallic_roughness_map.is_some()).then_some(PbrMaps {
        base_color,
        metallic_roughness: metallic_roughness_map,
        factor,
        metallic,
        roughness,
    });
    Ok((
        metallic_roughness(factor, metallic, roughness),
        maps,
        normal_map,
        notes,
    ))
}

const TEXTURE_TRANSFORM: &str = "KHR_texture_transform";

/// A material's reference to a texture: which, on which UV set, with which transform.
struct Slot<'a> {
    texture: gltf::Texture<'a>,
    tex_coord: u32,
    transform: Option<gltf::json::Value>,
}

impl<'a> Slot<'a> {
    fn of(info: gltf::texture::Info<'a>) -> Self {
        Slot {
            texture: info.texture(),
            tex_coord: info.tex_coord(),
            transform: info.extension_value(TEXTURE_TRANSFORM).cloned(),
        }
    }
}

/// `KHR_texture_transform`'s offset, rotation, scale and `texCoord` override, each with the
/// extension's default; a value of the wrong type or not finite is the error.
fn texture_transform(
    value: &gltf::json::Value,
) -> std::result::Result<(Vec2, f32, Vec2, Option<u32>), String> {
    let bad = |key: &str, want: &str| format!("{TEXTURE_TRANSFORM}.{key} is not {want}");
    let number = |v: &gltf::json::Value, key: &str| {
        v.as_f64()
            .map(|x| x as f32)
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(key, "a finite number"))
    };
    let pair = |key: &str, default: Vec2| match value.get(key) {
        None => Ok(default),
        Some(v) => match v.as_array().map(|a| a.as_slice()) {
            Some([x, y]) => Ok(Vec2::new(number(x, key)?, number(y, key)?)),
            _ => Err(bad(key, "an array of two numbers")),
        },
    };
    let offset = pair("offset", Vec2::ZERO)?;
    let scale = pair("scale", Vec2::ONE)?;
    let rotation = match value.get("rotation") {
        None => 0.0,
        Some(v) => number(v, "rotation")?,
    };
    let tex_coord = match value.get("texCoord") {
        None => None,
        Some(v) => Some(
            v.as_u64()
                .and_then(|t| u32::try_from(t).ok())
                .ok_or_else(|| bad("texCoord", "a non-negative integer"))?,
        ),
    };
    Ok((offset, rotation, scale, tex_coord))
}

/// A texture of the document as linear RGB (sRGB-decoded if `srgb`: base colour; as stored
/// otherwise: metallic–roughness), with its sampler; `None` for an image that is not 8-bit RGB
/// or RGBA.
fn texture(t: &gltf::Texture, images: &[gltf::image::Data], srgb: bool) -> Option<Texture> {
    use gltf::texture::{MagFilter, WrappingMode};
    let decode: Vec<f32> = (0..=255u8)
        .map(|v| {
            if srgb {
                srgb_decode(v as f32 / 255.0)
            } else {
                v as f32 / 255.0
            }
        })
        .collect();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    let image = images.get(t.source().index())?;
    let channels = match image.format {
        gltf::image::Format::R8G8B8 => 3,
        gltf::image::Format::R8G8B8A8 => 4,
        _ => return None,
    };
    let (w, h) = (image.width as usize, image.height as usize);
    if w == 0 || h == 0 || image.pixels.len() != w * h * channels {
        return None;
    }
    let texels = image
        .pixels
        .chunks_exact(channels)
        .map(|p| {
            Vec3::new(
                decode[p[0] as usize],
                decode[p[1] as usize],
                decode[p[2] as usize],
            )
        })
        .collect();
    let sampler = t.sampler();
    let filter = match sampler.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        _ => Filter::Bilinear,
    };
    Some(Texture::new(
        w,
        h,
        texels,
        [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
        filter,
    ))
}

/// The sRGB electro-optical transfer function (IEC 61966-2-1): an 8-bit texel to linear.
fn srgb_decode(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}
