#!/usr/bin/env python3
"""Builds the gallery's glTF scenes in Blender (the `bpy` module from PyPI) and writes them with
Blender's own glTF exporter, so that `scenes/gltf/*.glb` are files a real exporter wrote:

- cornell.glb: the Cornell box from its published geometry (Cornell University Program of
  Computer Graphics, "Cornell Box Data", in mm, here in metres), with the usual RGB versions of
  its measured reflectances (white 0.73, red [0.63, 0.065, 0.05], green [0.14, 0.45, 0.091]),
  lit by its published area light (an emissive quad 0.1 mm under the ceiling, which the
  exporter writes as an emissive material: relight reads it as a mesh light) and a weak fill;
- studio.glb: a checker-textured floor, a gold sphere (metallic 1, roughness 0.3), a red
  dielectric cube turned and scaled, a blue rough sphere; a spot, a point and a sun;
- shelf.glb: a row of five spheres from rough to smooth dielectric (roughness 1 … 0.1) and a
  textured back wall, under a sun and a spot;
- relief.glb: normal maps (Blender's Normal Map node, which the exporter writes as
  `normalTexture`; no TANGENT attribute, so both sides make MikkTSpace tangents): a floor of
  bevelled tiles, a wall of round studs and a dimpled sphere, under a low sun, a point light
  and a hard-edged spot (blend 0: the exporter writes innerConeAngle = outerConeAngle).

Run: `python3 tools/blender_scenes.py [OUT_DIR [NAME …]]` (default scenes/gltf, every scene);
`python3 tools/blender_scenes.py --test-data [DIR]` writes the test file tangents.glb (default
tests/data/gltf): a normal-mapped sphere and mirrored quad with Blender's own TANGENTs. Needs `pip install
bpy==4.2.0` (Python 3.11). The exporter's lighting mode is "SPEC" (its default: candela and lux,
683 lm/W), so relight's photometric import gives back Blender's watts: a point or spot light of
P W becomes P/(4π) W/sr, a sun of S W/m² stays S W/m².
"""

import math
import os
import sys

import bpy


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def to_blender(p):
    """A glTF (x, y, z) point, +y up, as Blender's (x, −z, y), +z up (the exporter maps back)."""
    x, y, z = p
    return (x, -z, y)


def material(name, color, metallic=0.0, roughness=0.5, image=None, normal_map=None):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Roughness"].default_value = roughness
    if image is not None:
        tex = m.node_tree.nodes.new("ShaderNodeTexImage")
        tex.image = image
        tex.interpolation = "Closest"
        m.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    if normal_map is not None:
        tex = m.node_tree.nodes.new("ShaderNodeTexImage")
        tex.image = normal_map
        tex.interpolation = "Linear"
        node = m.node_tree.nodes.new("ShaderNodeNormalMap")
        node.space = "TANGENT"
        node.uv_map = "UVMap"
        node.inputs["Strength"].default_value = 1.0
        m.node_tree.links.new(tex.outputs["Color"], node.inputs["Color"])
        m.node_tree.links.new(node.outputs["Normal"], bsdf.inputs["Normal"])
    return m


def height_normal_map(name, n, height, strength):
    """An n×n tangent-space normal map (non-colour data) of the height field `height(u, v)`
    (u, v in [0, 1), v up as in Blender's images): n = normalize(−s·∂h/∂u, −s·∂h/∂v, 1), by
    central differences, wrapped (the maps repeat)."""
    import numpy as np

    t = (np.arange(n) + 0.5) / n
    u, v = np.meshgrid(t, t)  # rows: v (Blender's pixel rows go up)
    h = height(u, v)
    du = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) * (n / 2.0)
    dv = (np.roll(h, -1, axis=0) - np.roll(h, 1, axis=0)) * (n / 2.0)
    normal = np.stack([-strength * du, -strength * dv, np.ones_like(h)], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    rgba = np.concatenate([(normal + 1.0) / 2.0, np.ones((n, n, 1))], axis=-1)
    image = bpy.data.images.new(name, n, n)
    image.colorspace_settings.name = "Non-Color"
    image.pixels = rgba.astype(np.float32).ravel().tolist()
    image.pack()
    return image


def mesh_object(name, vertices, faces, mat, uvs=None):
    """A mesh from glTF-space vertices (converted to Blender's axes) and polygon faces."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([to_blender(v) for v in vertices], [], faces)
    mesh.update()
    if uvs is not None:
        layer = mesh.uv_layers.new(name="UVMap")
        for poly in mesh.polygons:
            for li in poly.loop_indices:
                layer.data[li].uv = uvs[mesh.loops[li].vertex_index]
    obj = bpy.data.objects.new(name, mesh)
    obj.data.materials.append(mat)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def light(name, kind, position, power, color=(1.0, 1.0, 1.0), target=None, spot=None):
    data = bpy.data.lights.new(name, kind)
    data.color = color
    data.energy = power
    if kind == "SPOT":
        size, blend = spot
        data.spot_size = math.radians(size)
        data.spot_blend = blend
    if kind in ("POINT", "SPOT"):
        data.shadow_soft_size = 0.0
    obj = bpy.data.objects.new(name, data)
    obj.location = to_blender(position)
    bpy.context.scene.collection.objects.link(obj)
    if target is not None:
        aim(obj, target)
    return obj


def aim(obj, target):
    """Points the object's −z (lights, cameras) at a glTF-space target."""
    import mathutils

    direction = mathutils.Vector(to_blender(target)) - obj.location
    obj.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()


def camera(name, position, target, fov_y_degrees, width, height):
    data = bpy.data.cameras.new(name)
    data.sensor_fit = "VERTICAL"
    data.angle_y = math.radians(fov_y_degrees)
    obj = bpy.data.objects.new(name, data)
    obj.location = to_blender(position)
    bpy.context.scene.collection.objects.link(obj)
    aim(obj, target)
    scene = bpy.context.scene
    scene.camera = obj
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    return obj


def checker(name, n, a, b):
    image = bpy.data.images.new(name, n, n)
    pixels = []
    for y in range(n):
        for x in range(n):
            c = a if (x + y) % 2 == 0 else b
            pixels += [*c, 1.0]
    image.pixels = pixels
    image.pack()
    return image


def quad(name, corner, u, v, mat, uv_scale=None):
    c, u, v = corner, u, v
    verts = [
        c,
        tuple(c[i] + u[i] for i in range(3)),
        tuple(c[i] + u[i] + v[i] for i in range(3)),
        tuple(c[i] + v[i] for i in range(3)),
    ]
    uvs = None
    if uv_scale is not None:
        s = uv_scale
        uvs = [(0.0, 0.0), (s, 0.0), (s, s), (0.0, s)]
    return mesh_object(name, verts, [(0, 1, 2, 3)], mat, uvs)


def cornell():
    """The Cornell box, from the published vertex lists (mm → m)."""
    reset()
    mm = 0.001
    white = material("white", (0.73, 0.73, 0.73), roughness=1.0)
    red = material("red", (0.63, 0.065, 0.05), roughness=1.0)
    green = material("green", (0.14, 0.45, 0.091), roughness=1.0)

    def poly(name, points, mat):
        mesh_object(name, [tuple(c * mm for c in p) for p in points], [tuple(range(len(points)))], mat)

    # Published coordinates: x to the left wall, y up, z away from the camera (the camera
    # looks along +z). Here z is negated so that the camera looks along −z as glTF's do.
    def flip(points):
        return [(x, y, -z) for (x, y, z) in points]

    poly("floor", flip([(552.8, 0, 0), (0, 0, 0), (0, 0, 559.2), (549.6, 0, 559.2)]), white)
    poly("ceiling", flip([(556.0, 548.8, 0), (556.0, 548.8, 559.2), (0, 548.8, 559.2), (0, 548.8, 0)]), white)
    poly("back", flip([(549.6, 0, 559.2), (0, 0, 559.2), (0, 548.8, 559.2), (556.0, 548.8, 559.2)]), white)
    poly("right", flip([(0, 0, 559.2), (0, 0, 0), (0, 548.8, 0), (0, 548.8, 559.2)]), green)
    poly("left", flip([(552.8, 0, 0), (549.6, 0, 559.2), (556.0, 548.8, 559.2), (556.0, 548.8, 0)]), red)
    short = [
        [(130, 165, 65), (82, 165, 225), (240, 165, 272), (290, 165, 114)],
        [(290, 0, 114), (290, 165, 114), (240, 165, 272), (240, 0, 272)],
        [(130, 0, 65), (130, 165, 65), (290, 165, 114), (290, 0, 114)],
        [(82, 0, 225), (82, 165, 225), (130, 165, 65), (130, 0, 65)],
        [(240, 0, 272), (240, 165, 272), (82, 165, 225), (82, 0, 225)],
    ]
    tall = [
        [(423, 330, 247), (265, 330, 296), (314, 330, 456), (472, 330, 406)],
        [(423, 0, 247), (423, 330, 247), (472, 330, 406), (472, 0, 406)],
        [(472, 0, 406), (472, 330, 406), (314, 330, 456), (314, 0, 456)],
        [(314, 0, 456), (314, 330, 456), (265, 330, 296), (265, 0, 296)],
        [(265, 0, 296), (265, 330, 296), (423, 330, 247), (423, 0, 247)],
    ]
    for i, face in enumerate(short):
        poly(f"short_{i}", flip(face), white)
    for i, face in enumerate(tall):
        poly(f"tall_{i}", flip(face), white)
    # The published light: 343–213 × 227–332 mm at y = 548.7, facing down, an emission of
    # radiance 350 W/m²/sr (about the 15 W of a lamp: π·L·A = π·350·0.01365 = 15 W), warm; and a
    # weak fill near the camera.
    lamp = bpy.data.materials.new("ceiling_light")
    lamp.use_nodes = True
    bsdf = lamp.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.78, 0.78, 0.78, 1.0)
    bsdf.inputs["Emission Color"].default_value = (1.0, 0.85, 0.6, 1.0)
    bsdf.inputs["Emission Strength"].default_value = 350.0
    poly("ceiling_light", flip([(343.0, 548.7, 227.0), (343.0, 548.7, 332.0), (213.0, 548.7, 332.0), (213.0, 548.7, 227.0)]), lamp)
    light("fill", "POINT", (278 * mm, 273 * mm, 500 * mm), 3.0, (0.6, 0.7, 1.0))
    camera("camera", (278 * mm, 273 * mm, 800 * mm), (278 * mm, 273 * mm, 0.0), 39.3, 400, 400)


def studio():
    reset()
    check = checker("checker", 8, (0.8, 0.8, 0.8), (0.15, 0.15, 0.15))
    floor = material("checker_floor", (1.0, 1.0, 1.0), roughness=0.8, image=check)
    gold = material("gold", (1.0, 0.71, 0.29), metallic=1.0, roughness=0.3)
    red = material("red_plastic", (0.7, 0.08, 0.05), roughness=0.4)
    blue = material("blue_rough", (0.1, 0.2, 0.6), roughness=0.9)
    quad("floor", (-3.0, 0.0, 3.0), (6.0, 0.0, 0.0), (0.0, 0.0, -6.0), floor, uv_scale=1.0)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=24, radius=0.6, location=to_blender((-0.9, 0.6, 0.0)))
    bpy.context.active_object.data.materials.append(gold)
    bpy.ops.object.shade_smooth()
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=0.4, location=to_blender((1.3, 0.4, 0.8)))
    bpy.context.active_object.data.materials.append(blue)
    bpy.ops.object.shade_smooth()
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=to_blender((0.7, 0.35, -0.6)))
    cube = bpy.context.active_object
    cube.scale = (0.7, 0.7, 0.7)
    cube.rotation_euler = (0.0, 0.0, math.radians(30))
    cube.data.materials.append(red)
    light("key_spot", "SPOT", (2.5, 3.5, 2.5), 300.0, (1.0, 0.9, 0.8), target=(0.0, 0.3, 0.0), spot=(50.0, 0.3))
    light("fill_point", "POINT", (-3.0, 2.0, 2.0), 60.0, (0.6, 0.7, 1.0))
    sun = light("sun", "SUN", (0.0, 5.0, 0.0), 1.5, (1.0, 0.97, 0.9), target=(-1.0, 0.0, -2.0))
    sun.data.angle = 0.0
    camera("camera", (0.0, 1.8, 5.0), (0.0, 0.4, 0.0), 36.0, 480, 320)


def shelf():
    reset()
    stripes = checker("wall_tiles", 16, (0.75, 0.7, 0.6), (0.55, 0.5, 0.42))
    wall = material("tiled_wall", (1.0, 1.0, 1.0), roughness=0.9, image=stripes)
    board = material("board", (0.45, 0.3, 0.18), roughness=0.7)
    quad("wall", (-3.0, 0.0, -1.0), (6.0, 0.0, 0.0), (0.0, 3.0, 0.0), wall, uv_scale=1.0)
    quad("board", (-3.0, 0.0, 1.5), (6.0, 0.0, 0.0), (0.0, 0.0, -2.5), board)
    for i, roughness in enumerate([1.0, 0.6, 0.35, 0.2, 0.1]):
        m = material(f"sphere_r{roughness}", (0.2, 0.45, 0.7), roughness=roughness)
        bpy.ops.mesh.primitive_uv_sphere_add(segments=40, ring_count=20, radius=0.4, location=to_blender((-2.0 + i, 0.4, 0.2)))
        bpy.context.active_object.data.materials.append(m)
        bpy.ops.object.shade_smooth()
    sun = light("sun", "SUN", (0.0, 5.0, 0.0), 2.0, (1.0, 0.95, 0.85), target=(1.0, 0.0, -1.5))
    sun.data.angle = 0.0
    light("spot", "SPOT", (-2.5, 2.5, 2.5), 200.0, (0.7, 0.8, 1.0), target=(-1.0, 0.4, 0.2), spot=(35.0, 0.2))
    camera("camera", (0.0, 1.4, 5.0), (0.0, 0.6, 0.0), 32.0, 560, 280)


def relief():
    """Normal maps under grazing and hard light."""
    import numpy as np

    reset()

    def tiles(u, v):  # 4×4 bevelled tiles: flat tops, a 12% bevel down to the grout
        fu, fv = (u * 4) % 1.0, (v * 4) % 1.0
        edge = np.minimum(np.minimum(fu, 1 - fu), np.minimum(fv, 1 - fv))
        return np.clip(edge / 0.12, 0.0, 1.0) * 0.02

    def studs(u, v):  # 6×6 round studs: cos² bumps of radius 0.4 of a cell (smooth edges)
        fu, fv = (u * 6) % 1.0 - 0.5, (v * 6) % 1.0 - 0.5
        r = np.sqrt(fu * fu + fv * fv) / 0.4
        return np.where(r < 1.0, np.cos(np.minimum(r, 1.0) * np.pi / 2) ** 2, 0.0) * 0.02

    def dimples(u, v):  # 24×12 shallow dimples on the sphere's UV grid
        fu, fv = (u * 24) % 1.0 - 0.5, (v * 12) % 1.0 - 0.5
        r2 = (fu * fu + fv * fv) / 0.4**2
        return -np.clip(1.0 - r2, 0.0, 1.0) ** 2 * 0.01

    floor = material("tiled_floor", (0.6, 0.55, 0.5), roughness=0.6,
                     normal_map=height_normal_map("tiles_normal", 256, tiles, 2.0))
    wall = material("stud_wall", (0.35, 0.45, 0.6), roughness=0.5,
                    normal_map=height_normal_map("studs_normal", 256, studs, 3.0))
    ball = material("dimpled_ball", (0.8, 0.8, 0.78), roughness=0.35,
                    normal_map=height_normal_map("dimples_normal", 256, dimples, 4.0))
    quad("floor", (-2.0, 0.0, 2.0), (4.0, 0.0, 0.0), (0.0, 0.0, -4.0), floor, uv_scale=1.0)
    quad("wall", (-2.0, 0.0, -2.0), (4.0, 0.0, 0.0), (0.0, 2.5, 0.0), wall, uv_scale=1.0)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=32, radius=0.5, location=to_blender((0.3, 0.5, -0.3)))
    bpy.context.active_object.data.materials.append(ball)
    bpy.ops.object.shade_smooth()
    sun = light("low_sun", "SUN", (0.0, 5.0, 0.0), 2.5, (1.0, 0.9, 0.75), target=(-3.0, 0.0, -1.0))
    sun.data.angle = 0.0
    light("lamp", "POINT", (-1.2, 1.2, 1.0), 40.0, (0.8, 0.85, 1.0))
    light("hard_spot", "SPOT", (1.5, 2.2, 1.5), 150.0, (1.0, 1.0, 1.0), target=(0.3, 0.3, -0.5), spot=(40.0, 0.0))
    camera("camera", (0.0, 1.5, 3.8), (0.0, 0.6, -0.6), 40.0, 480, 360)
    # A second camera straight above the floor, for the Cycles check without grazing views.
    camera("top", (0.0, 4.0, 0.0), (0.0, 0.0, 0.0), 50.0, 480, 360)


def tangents():
    """Test data, not gallery: a smooth UV sphere and a quad with mirrored UVs (u running
    along −x: bitangent sign −1), normal-mapped, exported *with* Blender's MikkTSpace tangents
    (the TANGENT attribute), so that `tests/gltf.rs` can check relight's own MikkTSpace against
    them."""
    import numpy as np

    reset()
    bumps = height_normal_map("bumps", 16, lambda u, v: np.sin(2 * np.pi * u) * np.sin(2 * np.pi * v) * 0.05, 1.0)
    m = material("bumpy", (0.5, 0.5, 0.5), roughness=0.5, normal_map=bumps)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=0.5, location=(0.0, 0.0, 0.0))
    bpy.context.active_object.data.materials.append(m)
    bpy.ops.object.shade_smooth()
    obj = mesh_object("mirrored", [(1.0, 0.0, 0.0), (2.0, 0.0, 0.0), (2.0, 1.0, 0.0), (1.0, 1.0, 0.0)],
                      [(0, 1, 2, 3)], m, uvs=[(1.0, 0.0), (0.0, 0.0), (0.0, 1.0), (1.0, 1.0)])
    camera("camera", (0.0, 0.0, 3.0), (0.0, 0.0, 0.0), 40.0, 64, 64)
    return obj


def export(path, tangents=False):
    bpy.ops.export_scene.gltf(
        filepath=path,
        export_format="GLB",
        export_cameras=True,
        export_lights=True,
        export_yup=True,
        export_apply=True,
        export_tangents=tangents,
    )


def main():
    if sys.argv[1:2] == ["--test-data"]:
        out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "tests", "data", "gltf")
        os.makedirs(out, exist_ok=True)
        tangents()
        path = os.path.abspath(os.path.join(out, "tangents.glb"))
        export(path, tangents=True)
        print(f"wrote {path}")
        return
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "scenes", "gltf")
    os.makedirs(out, exist_ok=True)
    only = sys.argv[2:]  # optional: the scene names to build
    for build, name in [(cornell, "cornell"), (studio, "studio"), (shelf, "shelf"), (relief, "relief")]:
        if only and name not in only:
            continue
        build()
        path = os.path.abspath(os.path.join(out, name + ".glb"))
        export(path)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
    # bpy can crash while the interpreter tears it down (status 139, after all output): leave
    # before that, with the real status.
    sys.stdout.flush()
    os._exit(0)
