#!/usr/bin/env python3
"""Cross-check relight against Mitsuba 3 on the same scene.

    python3 tools/mitsuba_check.py SCENE.toml [--spp N] [--relight-spp M] [--relight BINARY] [-o DIR]
    python3 tools/mitsuba_check.py --all [--spp N] ...      # every scene in tools/mitsuba_scenes/

Reads a relight scene TOML, builds the equivalent Mitsuba 3 scene (`mi.load_dict`), and renders
each emitter alone on both sides (Mitsuba: twice, two seeds, for the noise floor; relight:
`relight direct` with a lighting file that disables the others), then sums them — light is
linear, and Mitsuba then never picks one light at random per sample. Writes `mitsuba.exr`,
`mitsuba_seed1.exr`, `relight.exr` (the sums, and `*.<light>.exr` per light), sRGB previews and a
signed `diff.png` into DIR, and prints, per light and in total, relative RMSE
sqrt(Σ(relight − mitsuba)² / Σ mitsuba²) over pixels where either image is nonzero, max abs
error, mean ratio Σrelight / Σmitsuba, and the noise floor (the RMSE between the two Mitsuba
seeds, / √2 for one render against a converged image). Exit status 1 if any scene could not be
compared.

Not needed by `cargo test`; needs `pip install -r tools/requirements.txt`.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
SCENES_DIR = Path(__file__).resolve().parent / "mitsuba_scenes"

mi = None  # imported lazily, so that --help works without mitsuba


class Unsupported(Exception):
    """The scene uses something Mitsuba 3 cannot reproduce exactly."""


def init_mitsuba(variant: str):
    global mi
    if mi is None:
        import mitsuba

        mi = mitsuba
        mi.set_variant(variant)
    return mi


# ---------------------------------------------------------------------------------------------
# relight TOML -> Mitsuba dict


def _vec(v, what):
    if not (isinstance(v, list) and len(v) == 3):
        raise Unsupported(f"{what}: expected a list of 3 numbers, got {v!r}")
    return [float(x) for x in v]


def _rgb(v):
    """An RGB list, or a scalar (then grey), as a Mitsuba spectrum."""
    if isinstance(v, (int, float)):
        return float(v)
    return {"type": "rgb", "value": [float(x) for x in v]}


def _sub(a, b):
    return [x - y for x, y in zip(a, b)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _norm(a):
    return math.sqrt(sum(x * x for x in a))


def quad_to_world(corner, u, v):
    """The affine map taking Mitsuba's `rectangle` ([-1,1]² in z = 0, normal +z) onto the
    parallelogram corner + a·u + b·v, (a, b) ∈ [0,1]²: (-1,-1) → corner, the +x edge → u, the +y
    edge → v, and z → normalize(u × v). Its determinant is positive, and normals transform by the
    inverse transpose, so Mitsuba's normal is normalize(u × v) — relight's quad normal."""
    n = _cross(u, v)
    ln = _norm(n)
    n = [x / ln for x in n]
    t = [corner[i] + 0.5 * u[i] + 0.5 * v[i] for i in range(3)]
    m = [[0.5 * u[i], 0.5 * v[i], n[i], t[i]] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]
    return mi.ScalarTransform4f(m)


def material_dict(m: dict, twosided: bool) -> dict:
    kind = m.get("type")
    name = m.get("name", "?")
    if kind == "lambert":
        bsdf = {"type": "diffuse", "reflectance": _rgb(m["albedo"])}
    elif kind == "torrance_sparrow":
        dist = m.get("distribution", "beckmann")
        if dist not in ("beckmann", "ggx"):
            raise Unsupported(f"material '{name}': distribution '{dist}' (Mitsuba: beckmann, ggx)")
        masking = m.get("masking", "smith")
        if masking != "smith":
            raise Unsupported(
                f"material '{name}': masking '{masking}' has no Mitsuba equivalent "
                "(Mitsuba's microfacet BSDFs use Smith masking only)"
            )
        alpha = float(m["alpha"])
        if "eta" in m or "k" in m:
            if "ior" in m or "diffuse_reflectance" in m:
                raise Unsupported(f"material '{name}': both conductor (eta, k) and dielectric keys")
            bsdf = {
                "type": "roughconductor",
                "distribution": dist,
                "alpha": alpha,
                "eta": _rgb(m["eta"]),
                "k": _rgb(m["k"]),
            }
            if "specular_reflectance" in m:
                bsdf["specular_reflectance"] = _rgb(m["specular_reflectance"])
        elif "ior" in m:
            bsdf = {
                "type": "roughplastic",
                "distribution": dist,
                "alpha": alpha,
                "int_ior": float(m["ior"]),
                "ext_ior": 1.0,
                "diffuse_reflectance": _rgb(m.get("diffuse_reflectance", [0.0, 0.0, 0.0])),
                "nonlinear": False,
            }
            if "specular_reflectance" in m:
                bsdf["specular_reflectance"] = _rgb(m["specular_reflectance"])
        else:
            raise Unsupported(
                f"material '{name}': torrance_sparrow needs either eta + k (conductor) or ior"
            )
    elif kind == "mirror":
        # A perfect mirror: Mitsuba's smooth conductor with material "none" reflects 100%,
        # scaled by specular_reflectance.
        bsdf = {"type": "conductor", "material": "none",
                "specular_reflectance": _rgb(m["reflectance"])}
    elif kind in ("phong", "blinn_phong", "measured"):
        why = ("Mitsuba 3 has no Phong-family BSDF" if kind != "measured" else
               "Mitsuba's `measured` plugin reads its own RGL format; no mapping is written")
        raise Unsupported(f"material '{name}': type '{kind}' has no exact Mitsuba 3 equivalent ({why})")
    else:
        raise Unsupported(f"material '{name}': unknown type '{kind}'")
    if twosided:
        bsdf = {"type": "twosided", "material": bsdf}
    return bsdf


def relight_envmap_bitmap(path: Path, k: int):
    """The lat-long map as relight reads it (texel (i, j) constant over
    u ∈ [i/W, (i+1)/W), v ∈ [j/H, (j+1)/H), θ = πv), resampled for Mitsuba's `envmap`, which
    puts texel (i', j') of a W'×H' bitmap at u = (i'+½)/W', θ = π·j'/(H'−1) (rows from pole to
    pole; measured on Mitsuba 3.9.1: its lookups at those directions return the texel exactly)
    and interpolates bilinearly. With W' = kW, H' = kH, each Mitsuba texel takes the relight
    texel its centre lies in, so the two maps differ only within ~1/k texel of relight's texel
    edges."""
    a = np.array(mi.Bitmap(str(path)), dtype=np.float32)[..., :3]
    h, w = a.shape[:2]
    W, H = k * w, k * h
    cols = np.minimum(((np.arange(W) + 0.5) / W * w).astype(np.int64), w - 1)
    v = np.arange(H) / (H - 1)
    rows = np.minimum((v * h).astype(np.int64), h - 1)
    out = np.ascontiguousarray(a[rows][:, cols])
    return mi.Bitmap(out, mi.Bitmap.PixelFormat.RGB)


def build_mitsuba_dict(scene: dict, base: Path, twosided: bool = False, env_upsample: int = 8):
    """The Mitsuba scene dict and a list of warnings. Raises Unsupported."""
    warnings = []
    r = scene.get("render", {})
    width, height = int(r.get("width", 256)), int(r.get("height", 256))
    bounces = int(r.get("max_bounces", 1))
    if r.get("sampler", "sobol") == "center":
        warnings.append(
            "render.sampler = 'center': relight samples pixel centres only, Mitsuba box-filters "
            "the whole pixel; edges will differ"
        )
    if "ambient" in scene:
        raise Unsupported(
            "[ambient]: relight's ambient term is unshadowed albedo (i = aλ), which no Mitsuba "
            "integrator reproduces; remove it to cross-check"
        )

    c = scene["camera"]
    sensor = {
        "type": "perspective",
        "fov_axis": "y",
        "fov": float(c.get("fov_y", 40.0)),  # relight's default
        "near_clip": 1e-3,
        "far_clip": 1e6,
        "to_world": mi.ScalarTransform4f().look_at(
            origin=_vec(c["position"], "camera.position"),
            target=_vec(c["look_at"], "camera.look_at"),
            up=_vec(c.get("up", [0.0, 1.0, 0.0]), "camera.up"),
        ),
        "film": {
            "type": "hdrfilm",
            "width": width,
            "height": height,
            "rfilter": {"type": "box"},
            "pixel_format": "rgb",
        },
        "sampler": {"type": "independent", "sample_count": 1},
    }

    d = {"type": "scene", "sensor": sensor}
    materials = {}
    for m in scene.get("material", []):
        materials[m["name"]] = material_dict(m, twosided)
    for name, bsdf in materials.items():
        d[f"bsdf_{name}"] = dict(bsdf, id=f"bsdf_{name}")

    for i, s in enumerate(scene.get("shape", [])):
        ref = {"type": "ref", "id": f"bsdf_{s['material']}"}
        kind = s["type"]
        if kind == "sphere":
            d[f"shape_{i}"] = {
                "type": "sphere",
                "center": _vec(s["center"], "center"),
                "radius": float(s["radius"]),
                "bsdf": ref,
            }
        elif kind == "quad":
            corner, u, v = (_vec(s[k], k) for k in ("corner", "u", "v"))
            d[f"shape_{i}"] = {
                "type": "rectangle",
                "to_world": quad_to_world(corner, u, v),
                "bsdf": ref,
            }
        elif kind == "mesh":
            shading = s.get("shading", "phong")
            if shading == "gouraud":
                raise Unsupported(
                    f"shape[{i}]: shading 'gouraud' (BRDF evaluated at the vertices and "
                    "interpolated) has no Mitsuba equivalent; use flat or phong"
                )
            path = base / s["file"]
            if path.suffix.lower() != ".obj":
                raise Unsupported(f"shape[{i}]: mesh file {path} is not an OBJ")
            d[f"shape_{i}"] = {
                "type": "obj",
                "filename": str(path),
                "face_normals": shading == "flat",
                "bsdf": ref,
            }
            if shading == "phong":
                warnings.append(
                    f"shape[{i}]: smooth mesh; relight starts shadow rays on Hanika's lifted "
                    "surface, Mitsuba does not, so terminators of coarse meshes differ slightly"
                )
        else:
            raise Unsupported(f"shape[{i}]: unknown type '{kind}'")

    emitters = []  # (key in the Mitsuba dict, relight light name or None for the environment)
    has_area = False
    for i, l in enumerate(scene.get("light", [])):
        color = [float(x) for x in l.get("color", [1.0, 1.0, 1.0])]
        kind = l["type"]
        if kind == "point":
            att = [float(x) for x in l.get("attenuation", [0.0, 0.0, 1.0])]
            if att != [0.0, 0.0, 1.0]:
                raise Unsupported(
                    f"light '{l['name']}': attenuation {att} — Mitsuba's point light is "
                    "physical inverse-square only ([0, 0, 1])"
                )
            emitters.append((f"light_{l['name']}", l["name"]))
            d[f"light_{l['name']}"] = {
                "type": "point",
                "position": _vec(l["position"], "position"),
                "intensity": _rgb([float(l["intensity"]) * c_ for c_ in color]),
            }
        elif kind == "directional":
            # relight's `direction` is the direction the light travels; so is Mitsuba's.
            emitters.append((f"light_{l['name']}", l["name"]))
            d[f"light_{l['name']}"] = {
                "type": "directional",
                "direction": _vec(l["direction"], "direction"),
                "irradiance": _rgb([float(l["irradiance"]) * c_ for c_ in color]),
            }
        elif kind in ("quad", "disk", "sphere"):
            # An area emitter on a shape that reflects nothing, as relight's emitters.
            if l.get("two_sided", False):
                raise Unsupported(f"light '{l['name']}': two-sided — Mitsuba's area emitter is one-sided")
            black = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}}
            emitter = {"type": "area", "radiance": _rgb([float(l["radiance"]) * c_ for c_ in color])}
            if kind == "quad":
                shape = {"type": "rectangle", "to_world": quad_to_world(
                    _vec(l["corner"], "corner"), _vec(l["u"], "u"), _vec(l["v"], "v"))}
            elif kind == "disk":
                # Mitsuba's disk: the unit disk in z = 0, normal +z.
                n = _vec(l["direction"], "direction")
                ln = _norm(n)
                n = [x / ln for x in n]
                # Turned from +z onto n about the unit axis z × n (Mitsuba's rotate does not
                # normalise its axis: a shorter one scales the disk).
                axis = _cross([0.0, 0.0, 1.0], n)
                la = _norm(axis)
                axis = [x / la for x in axis] if la > 1e-9 else [1.0, 0.0, 0.0]
                shape = {"type": "disk", "to_world": mi.ScalarTransform4f().translate(
                    _vec(l["position"], "position")).rotate(
                    axis=axis, angle=math.degrees(math.acos(max(-1.0, min(1.0, n[2]))))).scale(
                    float(l["radius"]))}
            else:
                shape = {"type": "sphere", "center": _vec(l["position"], "position"),
                         "radius": float(l["radius"])}
            shape.update(bsdf=black, emitter=emitter)
            emitters.append((f"light_{l['name']}", l["name"]))
            d[f"light_{l['name']}"] = shape
            has_area = True
        else:
            raise Unsupported(f"light '{l.get('name')}': unknown type '{kind}'")

    has_env = False
    if "environment" in scene:
        e = scene["environment"]
        if "file" not in e or "sh" in e or e.get("type") is not None:
            raise Unsupported(
                "[environment]: only `file` maps can be cross-checked (not inline `sh` or "
                "type = 'sky')"
            )
        if e.get("shadows", True) is not True:
            raise Unsupported("[environment] shadows = false has no Mitsuba equivalent")
        if e.get("enabled", True) is not True:
            pass
        else:
            path = base / e["file"]
            if env_upsample > 0:
                env = {"type": "envmap", "bitmap": relight_envmap_bitmap(path, env_upsample)}
                warnings.append(
                    f"[environment]: Mitsuba gets the map upsampled {env_upsample}× with "
                    "relight's texel centres (see relight_envmap_bitmap); --env-upsample 0 "
                    "passes the file itself"
                )
            else:
                env = {"type": "envmap", "filename": str(path)}
                warnings.append(
                    "[environment]: the file as Mitsuba's envmap: Mitsuba puts texel row j at "
                    "θ = π·j/(H−1) and interpolates bilinearly, relight at θ = π(j+½)/H, "
                    "piecewise constant — backgrounds differ by up to half a texel"
                )
            env["scale"] = float(e.get("scale", 1.0))
            rot = e.get("rotation")
            if rot is not None:
                env["to_world"] = mi.ScalarTransform4f().rotate(
                    axis=_vec(rot["axis"], "rotation.axis"), angle=float(rot["degrees"])
                )
            d["environment"] = env
            emitters.append(("environment", None))
            has_env = True

    if bounces == 1:
        # Direct lighting only. emitter_samples must stay 1: Mitsuba's `direct` divides
        # emitter samples by their count except for delta emitters (point, directional), which
        # it weights 1 each, so emitter_samples = N makes every delta light N times too bright
        # (measured: exactly 2× at N = 2, Mitsuba 3.9.1). BSDF samples only help with an
        # environment (delta lights are never hit by them).
        d["integrator"] = {
            "type": "direct",
            "emitter_samples": 1,
            "bsdf_samples": 1 if has_env or has_area else 0,
        }
    else:
        d["integrator"] = {"type": "path", "max_depth": bounces + 1, "rr_depth": 1000}
    return d, emitters, warnings


# ---------------------------------------------------------------------------------------------
# rendering


def render_mitsuba(scene_dict, spp: int, seed: int):
    scene = mi.load_dict(scene_dict)
    t = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=seed)
    a = np.array(img, dtype=np.float32)
    return a[..., :3], time.perf_counter() - t


def find_relight(explicit: str | None) -> Path:
    if explicit:
        return Path(explicit)
    p = REPO / "target" / "release" / "relight"
    if not p.exists():
        print("building relight (cargo build --release) ...", file=sys.stderr)
        subprocess.run(["cargo", "build", "--release"], cwd=REPO, check=True)
    return p


class RelightFailed(Exception):
    pass


def run_relight(binary: Path, scene_path: Path, spp: int, out_exr: Path, lighting: Path | None = None):
    cmd = [str(binary), "direct", str(scene_path)]
    if lighting is not None:
        cmd.append(str(lighting))
    cmd += ["--spp", str(spp), "-o", str(out_exr)]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        msg = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"
        if "unknown material type" in msg or "unknown field" in msg:
            msg += (
                "\n  (this relight build does not know this material yet — expected until the "
                "torrance_sparrow branch is merged; the Mitsuba side rendered fine)"
            )
        raise RelightFailed(msg)
    return read_exr(out_exr), dt


def read_exr(path: Path):
    bmp = mi.Bitmap(str(path))
    a = np.array(bmp, dtype=np.float32)
    if a.ndim == 2:
        a = a[..., None].repeat(3, axis=2)
    return a[..., :3]


def write_exr(path: Path, a):
    mi.Bitmap(np.ascontiguousarray(a, dtype=np.float32), mi.Bitmap.PixelFormat.RGB).write(str(path))


def _srgb8(a):
    a = np.clip(a, 0.0, 1.0)
    s = np.where(a <= 0.0031308, 12.92 * a, 1.055 * np.power(a, 1.0 / 2.4) - 0.055)
    return np.ascontiguousarray((s * 255.0 + 0.5).astype(np.uint8))


def write_png(path: Path, rgb8):
    mi.Bitmap(rgb8, mi.Bitmap.PixelFormat.RGB).write(str(path))


def write_diff_png(path: Path, relight, mitsuba, scale):
    """Signed difference (relight − Mitsuba), averaged over channels: red where relight is
    brighter, blue where darker; full colour at |diff| = scale."""
    d = (relight - mitsuba).mean(axis=2) / scale
    pos, neg = np.clip(d, 0, 1), np.clip(-d, 0, 1)
    img = np.stack([pos, np.zeros_like(d), neg], axis=2)
    # a dim grey of the reference underneath, to see where things are
    base = 0.25 * np.clip(mitsuba.mean(axis=2, keepdims=True) / max(np.percentile(mitsuba, 99), 1e-12), 0, 1)
    write_png(path, _srgb8(np.clip(img + base, 0, 1)))


def rel_rmse(a, b, mask):
    den = np.sum(b[mask] ** 2)
    return math.sqrt(np.sum((a[mask] - b[mask]) ** 2) / den) if den > 0 else float("nan")


def metrics(relight, mitsuba, mitsuba2):
    mask = np.any(relight != 0, axis=2) | np.any(mitsuba != 0, axis=2)
    ref = 0.5 * (mitsuba + mitsuba2)  # both seeds: half the Mitsuba noise variance
    m = {
        "pixels": int(mask.sum()),
        "rmse": rel_rmse(relight, mitsuba, mask),
        "rmse_both": rel_rmse(relight, ref, mask),
        "max_abs": float(np.max(np.abs(relight - mitsuba))),
        "peak": float(np.max(mitsuba)),
        "ratio": float(relight[mask].sum() / max(mitsuba[mask].sum(), 1e-30)),
        "ratio_rgb": [
            float(relight[mask][:, c].sum() / max(mitsuba[mask][:, c].sum(), 1e-30)) for c in range(3)
        ],
        # RMSE between two independent Mitsuba renders is √2 × the noise of one.
        "seeds": rel_rmse(mitsuba2, mitsuba, mask),
    }
    m["floor"] = m["seeds"] / math.sqrt(2.0)
    m["floor_both"] = m["seeds"] / 2.0
    return m


def only_lighting(emitters, keep: str, path: Path):
    """A relight lighting file that disables every emitter but `keep` (a Mitsuba dict key)."""
    lines = []
    for key, name in emitters:
        if key == keep:
            continue
        lines.append("[environment]" if name is None else f"[light.{name}]")
        lines.append("enabled = false\n")
    path.write_text("\n".join(lines))
    return path


def print_metrics(mt, indent="  "):
    print(f"{indent}pixels compared (either image nonzero): {mt['pixels']}")
    print(f"{indent}relative RMSE relight vs mitsuba      : {mt['rmse']:.4e}")
    print(f"{indent}relative RMSE relight vs mean of seeds: {mt['rmse_both']:.4e}")
    print(f"{indent}noise floor (mitsuba seed 0 vs 1)     : {mt['seeds']:.4e}  "
          f"→ expected RMSE vs a converged image {mt['floor']:.4e} (one seed), "
          f"{mt['floor_both']:.4e} (mean of seeds)")
    excess = math.sqrt(max(0.0, mt["rmse_both"] ** 2 - mt["floor_both"] ** 2))
    print(f"{indent}excess over the noise (mean of seeds) : {excess:.4e}  "
          "(relight's own noise + any systematic difference)")
    print(f"{indent}max abs error                         : {mt['max_abs']:.4e}  (peak {mt['peak']:.4e})")
    print(f"{indent}mean ratio relight/mitsuba            : {mt['ratio']:.5f}  "
          f"(R G B: {' '.join(f'{x:.5f}' for x in mt['ratio_rgb'])})")


def check_scene(scene_path: Path, args, out_dir: Path):
    """Returns a result row (dict); raises Unsupported."""
    with open(scene_path, "rb") as f:
        scene = tomllib.load(f)
    try:
        d, emitters, warnings = build_mitsuba_dict(scene, scene_path.parent, twosided=args.twosided,
                                                   env_upsample=args.env_upsample)
    except KeyError as e:
        raise Unsupported(f"missing key {e}") from None
    for w in warnings:
        print(f"  warning: {w}")
    out_dir.mkdir(parents=True, exist_ok=True)
    r = scene.get("render", {})
    w, h = int(r.get("width", 256)), int(r.get("height", 256))
    relight_spp = args.relight_spp or 2 * args.spp
    keys = [k for k, _ in emitters]
    # Light is linear: render each emitter alone on both sides and sum. Mitsuba then never
    # picks one light at random per sample, so its noise is only the pixel-area integration
    # (and the environment's), and each light is compared on its own too.
    groups = [[k] for k in keys] if (not args.joint and len(keys) > 1) else [keys]
    row = {
        "scene": scene_path.name, "size": f"{w}×{h}", "spp_mitsuba": args.spp,
        "spp_relight": relight_spp, "t_mitsuba": 0.0, "t_relight": 0.0, "lights": len(keys),
    }
    # Does this relight build load the scene at all? (`relight info` only parses and plans.)
    p = subprocess.run([str(args.binary), "info", str(scene_path)], capture_output=True, text=True)
    if p.returncode != 0:
        msg = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"
        known = "unknown material type" in msg or "unknown field" in msg
        spp = min(args.spp, 64)
        m1, t1 = render_mitsuba(d, spp, seed=args.seed)
        write_exr(out_dir / "mitsuba.exr", m1)
        write_png(out_dir / "mitsuba.png", _srgb8(m1 * 2.0 ** args.exposure))
        print(f"  relight cannot load this scene: {msg}")
        if known:
            print("  (expected until relight's torrance_sparrow material is merged: this build "
                  "does not know the material's keys)")
        print(f"  the Mitsuba side loads and renders: {spp} spp in {t1:.1f} s, wrote "
              f"{out_dir}/mitsuba.exr, mitsuba.png")
        row["error"] = ("relight cannot load it (material not in this build)" if known
                        else "relight cannot load it: " + msg[:80])
        return row
    print(f"  mitsuba {mi.variant()}: {w}×{h}, {args.spp} spp × 2 seeds"
          f"{' per emitter' if len(groups) > 1 else ''}; relight direct: {relight_spp} spp",
          flush=True)
    totals = None
    per = []
    for group in groups:
        # The others out; an area light's shape stays without its emitter (relight keeps a
        # disabled emitter's surface: it still blocks light).
        dd = {}
        for k, v in d.items():
            if k not in keys or k in group:
                dd[k] = v
            elif isinstance(v, dict) and "emitter" in v:
                dd[k] = {kk: vv for kk, vv in v.items() if kk != "emitter"}
        m1, t1 = render_mitsuba(dd, args.spp, seed=args.seed)
        row["t_mitsuba"] += t1
        label = "all" if len(groups) == 1 else group[0]
        if len(groups) > 1:
            lighting = only_lighting(emitters, group[0], out_dir / f"only_{label}.toml")
            exr = out_dir / f"relight.{label}.exr"
            write_exr(out_dir / f"mitsuba.{label}.exr", m1)
        else:
            lighting, exr = None, out_dir / "relight.exr"
        try:
            rl, tr = run_relight(args.binary, scene_path, relight_spp, exr, lighting)
        except RelightFailed as e:
            write_exr(out_dir / "mitsuba.exr", m1)
            write_png(out_dir / "mitsuba.png", _srgb8(m1 * 2.0 ** args.exposure))
            row["error"] = ("relight refused the scene (material not in this build?)"
                            if "this relight build" in str(e) else
                            "relight failed: " + str(e).splitlines()[0][:80])
            print(f"  mitsuba rendered ({t1:.1f} s, wrote {out_dir}/mitsuba.exr, .png); "
                  f"relight failed: {e}")
            return row
        row["t_relight"] += tr
        m2, t2 = render_mitsuba(dd, args.spp, seed=args.seed + 1)  # the noise floor
        if rl.shape != m1.shape:
            raise Unsupported(f"image sizes differ: relight {rl.shape}, mitsuba {m1.shape}")
        if len(groups) > 1:
            mt = metrics(rl, m1, m2)
            per.append((label, mt))
            print(f"    {label:<20} RMSE {mt['rmse']:.3e}  floor {mt['floor']:.3e}  "
                  f"ratio {mt['ratio']:.5f}  max abs {mt['max_abs']:.3e}  "
                  f"({t1:.1f} s + {t2:.1f} s Mitsuba, {tr:.1f} s relight)", flush=True)
        parts = (m1, m2, rl)
        totals = parts if totals is None else tuple(x + y for x, y in zip(totals, parts))
    m1, m2, rl = totals
    write_exr(out_dir / "mitsuba.exr", m1)
    write_exr(out_dir / "mitsuba_seed1.exr", m2)
    if len(groups) > 1:
        write_exr(out_dir / "relight.exr", rl)

    mt = metrics(rl, m1, m2)
    row.update(mt)
    row["per_light"] = per
    exposure = 2.0 ** args.exposure
    write_png(out_dir / "mitsuba.png", _srgb8(m1 * exposure))
    write_png(out_dir / "relight.png", _srgb8(rl * exposure))
    nz = np.any(m1 != 0, axis=2)
    scale = args.diff_scale * max(float(np.percentile(m1[nz], 99)) if nz.any() else 1.0, 1e-12)
    write_diff_png(out_dir / "diff.png", rl, m1, scale)
    print(f"  total ({row['t_mitsuba']:.1f} s Mitsuba per seed, {row['t_relight']:.1f} s relight):")
    print_metrics(mt)
    print(f"  wrote {out_dir}/: mitsuba.exr, mitsuba_seed1.exr, relight.exr, mitsuba.png, "
          f"relight.png, diff.png (full colour at |diff| = {scale:.3e})")
    return row


def print_table(rows):
    print()
    print("| scene | size | spp Mitsuba / relight | relative RMSE | noise floor (1 seed) | "
          "mean ratio | max abs | time Mitsuba (1 seed) / relight |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        if "error" in r:
            print(f"| {r['scene']} | {r.get('size', '')} | {r.get('spp_mitsuba', '')} / "
                  f"{r.get('spp_relight', '')} | — | — | — | — | {r['error']} |")
            continue
        print(f"| {r['scene']} | {r['size']} | {r['spp_mitsuba']} / {r['spp_relight']} | "
              f"{r['rmse']:.2e} | {r['floor']:.2e} | {r['ratio']:.4f} | {r['max_abs']:.2e} | "
              f"{r['t_mitsuba']:.1f} s / {r['t_relight']:.1f} s |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", nargs="?", type=Path, help="relight scene TOML")
    ap.add_argument("--all", action="store_true", help=f"every scene in {SCENES_DIR}")
    ap.add_argument("--spp", type=int, default=512,
                    help="Mitsuba samples per pixel, per seed and emitter (default 512)")
    ap.add_argument("--relight-spp", type=int, default=None,
                    help="relight samples per pixel (default 2 × --spp; relight uses Sobol points)")
    ap.add_argument("--relight", dest="binary", default=None,
                    help="relight binary (default: target/release/relight, built if missing)")
    ap.add_argument("-o", "--out", type=Path, default=Path("mitsuba-check"),
                    help="output directory (with --all: one subdirectory per scene)")
    ap.add_argument("--variant", default="scalar_rgb",
                    help="Mitsuba variant (default scalar_rgb; llvm_ad_rgb needs libLLVM >= 16, e.g. apt-get install libllvm19 and DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so: with 14 or 15 it aborts, 'LLVM ERROR: Cannot select ... fmaximum')")
    ap.add_argument("--joint", action="store_true",
                    help="render all emitters together (Mitsuba then samples one light at random "
                         "per sample: noisier); default: each emitter alone, then summed")
    ap.add_argument("--seed", type=int, default=0, help="Mitsuba seed of the first render")
    ap.add_argument("--twosided", action="store_true",
                    help="wrap every BSDF in Mitsuba's `twosided` (relight shades both sides of "
                         "quads and meshes; the default one-sided BSDFs expose orientation errors)")
    ap.add_argument("--env-upsample", type=int, default=8,
                    help="give Mitsuba the environment map upsampled k× with relight's texel "
                         "placement (default 8); 0 passes the file (texel rows then differ by up "
                         "to half a texel)")
    ap.add_argument("--exposure", type=float, default=0.0, help="EV for the PNG previews")
    ap.add_argument("--diff-scale", type=float, default=0.1,
                    help="diff.png saturates at this fraction of the reference's 99th percentile")
    args = ap.parse_args(argv)
    if args.all == (args.scene is not None):
        ap.error("give either SCENE.toml or --all")

    init_mitsuba(args.variant)
    args.binary = find_relight(args.binary)
    scenes = sorted(SCENES_DIR.glob("*.toml")) if args.all else [args.scene]
    rows, failed = [], False
    for s in scenes:
        print(f"{s}:")
        out = args.out / s.stem if args.all else args.out
        try:
            rows.append(check_scene(s, args, out))
        except Unsupported as e:
            print(f"  cannot cross-check: {e}")
            rows.append({"scene": s.name, "error": f"unsupported: {e}"})
        if "error" in rows[-1]:
            failed = True
    if args.all or len(rows) > 1:
        print_table(rows)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
