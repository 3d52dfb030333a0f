"""Writes the two generated scenes of tools/render_bench.py into a folder: `big_mesh.toml`, a
displaced grid of 100,352 triangles (Phong-shaded) under a point light and a sun, and
`lights16.toml`, three spheres on a floor under 16 coloured point lights. Generated, not
committed: the mesh is 7 MB of OBJ text. Two variants of lights16 that the bench does not run,
for the lights' shading (docs/performance.md, "Point and spot lights in vector lanes"):
`lights16_ranges.toml`, every other light with a range, and `lights16_spots.toml`, every other
light a spot light pointing down."""

import math
import sys
from pathlib import Path


def big_mesh(path: Path, n: int = 224):
    """An n×n grid of quads over [-2, 2]², two triangles each, heights from a few sines."""
    lines = []
    for j in range(n + 1):
        for i in range(n + 1):
            x, z = -2 + 4 * i / n, -2 + 4 * j / n
            y = 0.25 * math.sin(3 * x) * math.cos(2 * z) + 0.1 * math.sin(7 * x + 5 * z)
            lines.append(f"v {x:.6f} {y:.6f} {z:.6f}")
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i + 1
            b, c, d = a + 1, a + n + 2, a + n + 1
            lines.append(f"f {a} {d} {c}")
            lines.append(f"f {a} {c} {b}")
    path.write_text("\n".join(lines) + "\n")
    return 2 * n * n


HEADER = """[render]
width = 256
height = 192
spp = 64
seed = 0

[camera]
position = [0.0, 2.6, 4.6]
look_at = [0.0, 0.0, 0.0]
fov_y = 40.0
"""


def main(out: Path):
    out.mkdir(parents=True, exist_ok=True)
    triangles = big_mesh(out / "big_mesh.obj")
    (out / "big_mesh.toml").write_text(
        f"# {triangles} triangles (tools/render_bench_scenes.py)\n" + HEADER + """
[[material]]
name = "clay"
type = "lambert"
albedo = [0.7, 0.55, 0.4]

[[shape]]
type = "mesh"
file = "big_mesh.obj"
shading = "phong"
material = "clay"

[[light]]
name = "key"
type = "point"
position = [1.5, 3.0, 2.0]
intensity = 30.0

[[light]]
name = "sun"
type = "directional"
direction = [-0.5, -1.0, -0.3]
irradiance = 1.0
""")
    for name, variant in [("lights16", None), ("lights16_ranges", "range"),
                          ("lights16_spots", "spot")]:
        (out / f"{name}.toml").write_text(lights16(variant))


def lights16(variant):
    """lights16's text; with `variant` "range" or "spot", every other light given a range
    (3.6 to 7.8) or made a spot light pointing down (25° inner, 40° outer half-angle)."""
    lights = []
    for k in range(16):
        a = 2 * math.pi * k / 16
        r, g, b = (0.5 + 0.5 * math.cos(a + s) for s in (0.0, 2.1, 4.2))
        kind, extra = "point", ""
        if variant == "range" and k % 2 == 1:
            extra = f"range = {3.0 + 0.3 * (k + 1):.1f}\n"
        if variant == "spot" and k % 2 == 1:
            kind = "spot"
            extra = "direction = [0.1, -1.0, 0.05]\ninner_cone = 25.0\nouter_cone = 40.0\n"
        lights.append(
            f'[[light]]\nname = "l{k}"\ntype = "{kind}"\n'
            f"position = [{3 * math.cos(a):.4f}, {1.5 + 0.5 * math.sin(3 * a):.4f}, {3 * math.sin(a):.4f}]\n"
            f"intensity = 3.0\ncolor = [{r:.3f}, {g:.3f}, {b:.3f}]\n" + extra
        )
    what = {None: "16 point lights", "range": "16 point lights, 8 with a range",
            "spot": "8 point and 8 spot lights"}[variant]
    return (
        f"# {what} (tools/render_bench_scenes.py)\n" + HEADER + """
[[material]]
name = "white"
type = "lambert"
albedo = [0.8, 0.8, 0.8]

[[material]]
name = "floor"
type = "lambert"
albedo = [0.5, 0.5, 0.5]

[[shape]]
type = "quad"
corner = [-6.0, 0.0, 6.0]
u = [12.0, 0.0, 0.0]
v = [0.0, 0.0, -12.0]
material = "floor"

[[shape]]
type = "sphere"
center = [-1.1, 0.5, 0.0]
radius = 0.5
material = "white"

[[shape]]
type = "sphere"
center = [0.0, 0.5, -0.4]
radius = 0.5
material = "white"

[[shape]]
type = "sphere"
center = [1.1, 0.5, 0.0]
radius = 0.5
material = "white"

""" + "\n".join(lights))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "render-bench-scenes"))
