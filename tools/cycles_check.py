#!/usr/bin/env python3
"""Cross-check relight against Blender Cycles on the same glTF file.

    python3 tools/cycles_check.py SCENE.glb [--spp N] [--relight-spp M] [--height H] [-o DIR]
    python3 tools/cycles_check.py --all ...        # every scenes/gltf/*.glb
    python3 tools/cycles_check.py --bump-term      # Cycles' normal-map shadowing, measured

Imports the file into Blender with Blender's own glTF importer (lighting mode "SPEC", its
default: candela and lux back to watts at 683 lm/W, so a point light of I cd becomes a
P = 4π·I/683 W lamp and a sun of E lx an E/683 W/m² sun), renders each light alone with Cycles
(CPU, direct lighting only: `max_bounces = 0`, as relight's default `max_bounces = 1`; box
pixel filter of one pixel, as relight's; black world; hard shadows: every lamp's radius and
the sun's angle set to 0; an emissive material, which relight reads as a mesh light named
after it, alone by setting every other one's Emission Strength to 0), twice with two seeds
for the noise floor, and renders the same
light with `relight direct` (the glTF wrapped in a scene file of the same size, the other
lights disabled by a lighting file). Prints per light: relative RMSE
sqrt(Σ(relight − cycles)²/Σ cycles²) over pixels where either is nonzero, the same against the
mean of the two seeds, the noise floor (seed 0 vs seed 1, /√2 and /2), and the mean ratio
Σrelight/Σcycles per channel. Writes the EXRs and sRGB previews into DIR.

Known differences it measures rather than hides: Blender's Principled BSDF (multiple-scattering
GGX, energy compensation) is close to, not equal to, glTF's reference model that relight uses
(`gltf_pbr`); Blender's spot light falls off by a smoothstep of its blend, glTF's (relight's)
by a squared linear ramp in the cosine, and Blender's importer maps glTF's cone angles to
`spot_size`/`spot_blend`, so the penumbra differs; on a normal-mapped surface Cycles multiplies
the light by a shadowing term for the bent normal (Estevez et al. 2019, "A microfacet-based
shadowing function to solve the bump terminator problem"; Cycles' `bump_shadowing_term`) that
glTF does not have. `--bump-term` measures that term alone: a plane with a constant tilted
normal map and a Diffuse BSDF under a sun, Cycles against ρ/π·(n·l) and against ρ/π·(n·l)
times the term, g = (Ng·l)/((n·l)(Ng·n)), G = 1 for g ≥ 1, else −g³ + g² + g.
docs/gltf.md has the tables.

Not needed by `cargo test`; needs `pip install bpy==4.2.0 numpy` (Python 3.11).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
import mitsuba_check as mc  # noqa: E402  (its metrics; Mitsuba itself is not imported)


def find_relight(explicit):
    if explicit:
        return Path(explicit)
    for p in (REPO / "target/release/relight", REPO / "target/debug/relight"):
        if p.exists():
            return p
    raise SystemExit("build relight first: cargo build --release")


def scene_size(relight: Path, glb: Path, height: int, camera=None):
    """relight's width for `height` at the camera's aspect (from `relight info`)."""
    with tempfile.TemporaryDirectory() as tmp:
        wrapper = Path(tmp) / "size.toml"
        wrapper.write_text(gltf_shape(glb, camera))
        out = subprocess.run([str(relight), "info", str(wrapper)], capture_output=True, text=True, check=True).stdout
    first = out.splitlines()[0]  # "scene PATH: W×H, …"
    w, h = first.split(": ", 1)[1].split(",")[0].split("×")
    return max(1, round(height * int(w) / int(h))), height


def gltf_shape(glb: Path, camera=None):
    """A scene file's `[[shape]]` table bringing in `glb`, with its camera `camera`."""
    text = f"[[shape]]\ntype = \"gltf\"\nfile = \"{glb.resolve()}\"\n"
    return text + (f"camera = \"{camera}\"\n" if camera else "")


def light_names(relight: Path, glb: Path):
    out = subprocess.run([str(relight), "info", str(glb)], capture_output=True, text=True, check=True).stdout
    return [line.split()[0][len("light."):] for line in out.splitlines() if line.strip().startswith("light.")]


def read_exr(path: Path):
    import bpy

    image = bpy.data.images.load(str(path))
    w, h = image.size
    a = np.array(image.pixels[:], dtype=np.float32).reshape(h, w, 4)[::-1, :, :3]
    bpy.data.images.remove(image)
    return np.ascontiguousarray(a)


def render_cycles(glb: Path, light: str, width: int, height: int, spp: int, seed: int, out: Path, camera=None):
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(glb))
    scene = bpy.context.scene
    cameras = [o for o in scene.objects if o.type == "CAMERA" and (camera is None or o.name == camera)]
    if not cameras:
        raise SystemExit(f"{glb}: no camera named {camera}")
    # The importer keeps the file's order; relight's default is the file's first camera too.
    scene.camera = cameras[0]
    lamps = [o for o in scene.objects if o.type == "LIGHT"]
    # The importer names lamp objects after the nodes; relight made the same names layer-safe.
    def safe(n):
        return "".join(c if c.isalnum() or c in "_-" else "_" for c in n)
    # An emissive material is a mesh light in relight, named after the material: it is "on"
    # when its Principled BSDF keeps its Emission Strength, "off" at strength 0.
    emissive = {}
    for m in bpy.data.materials:
        nodes = m.node_tree.nodes if m.use_nodes and m.node_tree else []
        for n in nodes:
            if n.type == "BSDF_PRINCIPLED" and n.inputs["Emission Strength"].default_value > 0:
                emissive[safe(m.name)] = n.inputs["Emission Strength"]
    chosen = [o for o in lamps if safe(o.name) == light]
    if len(chosen) != 1 and light not in emissive:
        raise SystemExit(f"{glb}: light {light} not found among {[o.name for o in lamps]} "
                         f"or the emissive materials {sorted(emissive)}")
    for o in lamps:
        o.hide_render = not chosen or o is not chosen[0]
        o.data.shadow_soft_size = 0.0
        if o.data.type == "SUN":
            o.data.angle = 0.0
    for name, strength in emissive.items():
        if name != light:
            strength.default_value = 0.0
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = spp
    scene.cycles.seed = seed
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = 0
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.filter_width = 1.0
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.exposure = 0.0
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = str(out)
    t = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    return time.perf_counter() - t


def run_relight(relight: Path, glb: Path, light: str, others, width, height, spp, work: Path, out: Path, camera=None):
    wrapper = work / f"{glb.stem}_{width}x{height}.toml"
    wrapper.write_text(f"[render]\nwidth = {width}\nheight = {height}\nspp = {spp}\n\n" + gltf_shape(glb, camera))
    lighting = work / f"only_{light}.toml"
    lighting.write_text("".join(f"[light.{o}]\nenabled = false\n" for o in others if o != light))
    t = time.perf_counter()
    subprocess.run([str(relight), "direct", str(wrapper), str(lighting), "-o", str(out)], check=True,
                   capture_output=True)
    return time.perf_counter() - t


def check(glb: Path, args, out_dir: Path, relight: Path):
    width, height = scene_size(relight, glb, args.height, args.camera)
    names = light_names(relight, glb)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for light in names:
            view = f".{args.camera}" if args.camera else ""
            c0, c1, r = (out_dir / f"{glb.stem}{view}.{light}.{k}.exr" for k in ("cycles0", "cycles1", "relight"))
            t_cycles = render_cycles(glb, light, width, height, args.spp, 0, c0, args.camera)
            render_cycles(glb, light, width, height, args.spp, 1, c1, args.camera)
            t_relight = run_relight(relight, glb, light, names, width, height, args.relight_spp, work, r, args.camera)
            m = mc.metrics(read_exr(r), read_exr(c0), read_exr(c1))
            m.update(scene=glb.stem + (f" ({args.camera})" if args.camera else ""), light=light,
                     t_cycles=t_cycles, t_relight=t_relight)
            rows.append(m)
            print(f"{glb.stem} / {light}: {width}×{height}, Cycles {args.spp} spp in {t_cycles:.1f} s, "
                  f"relight direct {args.relight_spp} spp in {t_relight:.1f} s")
            mc.print_metrics(m)
    return rows


def bump_term_case(tilt_deg, sun_elevation_deg, sun_azimuth_deg):
    """Cycles' radiance from a plane (z up) whose normal map tilts the normal by `tilt_deg`
    towards +x, Diffuse BSDF of albedo 0.5, under a unit sun; and the two predictions."""
    import bpy
    import mathutils

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    mesh = bpy.data.meshes.new("plane")
    mesh.from_pydata([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2, 3)])
    mesh.update()
    uv = mesh.uv_layers.new(name="UVMap")
    for poly in mesh.polygons:
        for li in poly.loop_indices:
            x, y, _ = mesh.vertices[mesh.loops[li].vertex_index].co
            uv.data[li].uv = ((x + 1) / 2, (y + 1) / 2)
    plane = bpy.data.objects.new("plane", mesh)
    scene.collection.objects.link(plane)
    t = math.radians(tilt_deg)
    n = np.array([math.sin(t), 0.0, math.cos(t)])
    image = bpy.data.images.new("normal", 4, 4, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"
    image.pixels = [*((n + 1) / 2), 1.0] * 16
    m = bpy.data.materials.new("m")
    m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    output = nodes["Material Output"]
    nodes.remove(nodes["Principled BSDF"])
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (0.5, 0.5, 0.5, 1.0)
    tex = nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = image, "Closest"
    normal_map = nodes.new("ShaderNodeNormalMap")
    normal_map.uv_map = "UVMap"
    links.new(tex.outputs["Color"], normal_map.inputs["Color"])
    links.new(normal_map.outputs["Normal"], diffuse.inputs["Normal"])
    links.new(diffuse.outputs["BSDF"], output.inputs["Surface"])
    plane.data.materials.append(m)
    sun = bpy.data.lights.new("sun", "SUN")
    sun.energy, sun.angle = 1.0, 0.0
    sun_object = bpy.data.objects.new("sun", sun)
    scene.collection.objects.link(sun_object)
    e, a = math.radians(sun_elevation_deg), math.radians(sun_azimuth_deg)
    l = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])  # to the sun
    sun_object.rotation_euler = mathutils.Vector(-l).to_track_quat("-Z", "Y").to_euler()
    cam = bpy.data.cameras.new("camera")
    cam.type, cam.ortho_scale = "ORTHO", 1.0
    cam_object = bpy.data.objects.new("camera", cam)
    cam_object.location = (0.0, 0.0, 3.0)
    scene.collection.objects.link(cam_object)
    scene.camera = cam_object
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.samples, scene.cycles.max_bounces, scene.cycles.use_denoising = 4, 0, False
    scene.render.resolution_x = scene.render.resolution_y = 8
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "plane.exr"
        scene.render.filepath = str(out)
        bpy.ops.render.render(write_still=True)
        cycles = float(read_exr(out)[:, :, 0].mean())
    ng = np.array([0.0, 0.0, 1.0])
    plain = 0.5 / math.pi * max(0.0, float(n @ l))
    g = float(ng @ l) / (float(n @ l) * float(ng @ n)) if n @ l > 0 else 0.0
    term = 1.0 if g >= 1.0 else (0.0 if g < 0.0 else -g**3 + g**2 + g)
    return cycles, plain, term


def bump_term():
    print("| tilt | sun elevation, azimuth | Cycles | ρ/π·(n·l) | ratio | shadowing term G |")
    print("|---|---|---|---|---|---|")
    for tilt, elevation, azimuth in [(30, 90, 0), (30, 60, 0), (30, 45, 90), (30, 30, 0), (30, 15, 0), (0, 30, 0)]:
        cycles, plain, term = bump_term_case(tilt, elevation, azimuth)
        print(f"| {tilt}° | {elevation}°, {azimuth}° | {cycles:.5f} | {plain:.5f} | {cycles / plain:.4f} | {term:.4f} |")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("glb", nargs="*", type=Path)
    p.add_argument("--all", action="store_true", help="every scenes/gltf/*.glb")
    p.add_argument("--spp", type=int, default=256, help="Cycles samples per pixel (default 256)")
    p.add_argument("--relight-spp", type=int, default=256)
    p.add_argument("--height", type=int, default=240, help="image height (width by the camera's aspect)")
    p.add_argument("--relight", help="the relight binary (default target/release/relight)")
    p.add_argument("--camera", help="a camera by node name (default: the file's first)")
    p.add_argument("-o", "--output", type=Path, default=Path("cycles-check"))
    p.add_argument("--bump-term", action="store_true", help="measure Cycles' normal-map shadowing term alone")
    args = p.parse_args(argv)
    if args.bump_term:
        bump_term()
        return
    files = sorted((REPO / "scenes/gltf").glob("*.glb")) if args.all else args.glb
    if not files:
        p.error("give a .glb or --all")
    relight = find_relight(args.relight)
    args.output.mkdir(parents=True, exist_ok=True)
    rows = []
    for glb in files:
        rows += check(glb, args, args.output, relight)
    print("\n| scene | light | rel. RMSE | vs mean of seeds | noise floor (one seed / mean) | mean ratio R G B |")
    print("|---|---|---|---|---|---|")
    for m in rows:
        print(f"| {m['scene']} | {m['light']} | {m['rmse']:.4f} | {m['rmse_both']:.4f} | "
              f"{m['floor']:.4f} / {m['floor_both']:.4f} | {' '.join(f'{x:.3f}' for x in m['ratio_rgb'])} |")


if __name__ == "__main__":
    main()
    # bpy can crash while the interpreter tears it down (status 139, after all output): leave
    # before that, with the real status.
    sys.stdout.flush()
    os._exit(0)
