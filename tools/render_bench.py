"""Render speed of relight against Mitsuba 3's llvm_ad_rgb variant on the same scenes, in one
run (issue: render speed). Per scene, both renderers at several spp against a common
reference (Mitsuba llvm at --reference-spp, two seeds averaged):

- time per sample: a relight basis render (every term, every light sampled at every sample)
  against one Mitsuba render of one configuration (its `direct` integrator picks one emitter
  per sample), camera samples per second and shadow rays per second (counted from the scene:
  relight casts one per light per hit, Mitsuba one per hit, both plus a BSDF ray per hit where
  the scene has an environment or an area light);
- time to equal error: each renderer's relative RMSE against the reference, with the
  reference's own noise taken out in quadrature (E[e²] = e_true² + e_ref², e_ref from the
  two reference seeds), is fitted as c·spp^(−a) over its spp levels, and the time each needs
  to reach the error Mitsuba reaches at its middle level is read off its own fit, times its
  time per sample (both measured at Mitsuba's middle level, the best of `--repeat` runs each,
  interleaved). relight runs at fewer spp (`--relight-spp`, default 1 4 16):
  its error at 64 spp is already below what a reference of a few thousand Mitsuba samples
  can resolve.

The relit image is `relight apply` of the basis with the scene's own lighting. Mitsuba's
time excludes scene loading (which builds its BVH) and its first (JIT-compiling) render;
relight's is the render time it reports (no scene loading, no file writing) less the time it
reports building its BVH, so that both time the same work. `--speed-only` shows relight's
time with and without the BVH build (a build older than that report shows it with).

Needs Mitsuba 3 with libLLVM ≥ 16 (`apt-get install libllvm19`; 14 and 15 abort). cargo
test and cargo bench do not need any of this.

    python3 tools/render_bench.py [SCENE.toml ...] [--spp 16 64 256] [--reference-spp 4096]
"""

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

TOOLS = Path(__file__).resolve().parent
REPO = TOOLS.parent
sys.path.insert(0, str(TOOLS))
import mitsuba_check as mc  # noqa: E402
import render_bench_scenes  # noqa: E402


def find_libllvm():
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return
    for d in ["/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib"]:
        for v in range(22, 15, -1):
            for name in (f"libLLVM-{v}.so", f"libLLVM.so.{v}", f"libLLVM.so.{v}.1"):
                p = Path(d) / name
                if p.exists():
                    os.environ["DRJIT_LIBLLVM_PATH"] = str(p)
                    return
    sys.exit("error: no libLLVM ≥ 16 found (apt-get install libllvm19): Mitsuba's llvm variant aborts with 14 and 15")


def relight_render(binary, scene, spp, work):
    basis, image = work / "basis.exr", work / "relit.exr"
    p = subprocess.run([str(binary), "render", str(scene), "--spp", str(spp), "-o", str(basis)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(p.stderr.strip().splitlines()[-1])
    seconds = float(re.search(r"in ([0-9.]+) s", p.stdout).group(1))
    # The BVH build, if this build reports it (older ones do not: then None).
    built = re.search(r"\(([0-9.]+) s of it building the BVH\)", p.stdout)
    bvh = float(built.group(1)) if built else None
    p = subprocess.run([str(binary), "apply", str(basis), "-o", str(image)], capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(p.stderr.strip().splitlines()[-1])
    return mc.read_exr(image), seconds, bvh


def render_seconds(binary, scene, spp, work):
    """relight's image and its time without the BVH build (the work Mitsuba's time covers)."""
    img, seconds, bvh = relight_render(binary, scene, spp, work)
    return img, seconds - (bvh or 0.0)


def fit(spps, errors):
    """log e = log c − a log s, least squares."""
    x, y = np.log(np.array(spps, float)), np.log(np.array(errors, float))
    slope, intercept = np.polyfit(x, y, 1)
    return math.exp(intercept), -slope


def spp_for(c, a, error):
    """The spp at which the fit reaches `error`; at least 1 (a render has whole samples)."""
    return max(1.0, (c / error) ** (1.0 / a))


def shadow_rays_per_hit(scene: dict):
    """Shadow (and BSDF-sampled) rays per camera hit: relight's, Mitsuba's. relight casts one
    per light, one for the environment's transfer (with shadows), and a BRDF ray per area
    light only at a glossy surface (its MIS; at a Lambertian one the emitter's point alone);
    Mitsuba's `direct` one emitter ray and, with an area light or an environment, one BSDF
    ray. View rays are camera rays, not counted here."""
    lights = scene.get("light", [])
    area = [l for l in lights if l.get("type") in ("quad", "disk", "sphere")]
    env = "environment" in scene
    glossy = any(m.get("type", "lambert") != "lambert" for m in scene.get("material", []))
    ours = (len(lights) + (1 if env and scene["environment"].get("shadows", True) else 0)
            + (len(area) if glossy else 0))
    theirs = (1 if lights or env else 0) + (1 if (area or env) else 0)
    return ours, theirs


def bench_scene(path: Path, args, binary, work):
    with open(path, "rb") as f:
        scene = tomllib.load(f)
    if scene.get("render", {}).get("max_bounces", 1) != 1:
        return None
    d, _, _ = mc.build_mitsuba_dict(scene, path.parent)
    r = scene.get("render", {})
    w, h = int(r.get("width", 256)), int(r.get("height", 256))
    mc.render_mitsuba(d, 1, seed=99)  # JIT compile
    ref1, _ = mc.render_mitsuba(d, args.reference_spp, seed=1000)
    ref2, _ = mc.render_mitsuba(d, args.reference_spp, seed=2000)
    reference = 0.5 * (ref1 + ref2)
    mask = np.any(reference != 0, axis=2)
    hits = float(mask.mean())
    # The reference's own relative RMSE (the mean of two seeds: half of one seed's variance).
    e_ref = mc.rel_rmse(ref1, ref2, mask) / 2.0

    def error(img):
        e = mc.rel_rmse(img, reference, mask)
        return math.sqrt(max(e * e - e_ref * e_ref, (0.1 * e) ** 2))

    rows = {"mitsuba": [], "relight": []}
    for spp in args.spp:
        img, t = mc.render_mitsuba(d, spp, seed=spp)
        rows["mitsuba"].append((spp, t, error(img)))
    for spp in args.relight_spp:
        img, t = render_seconds(binary, path, spp, work)
        rows["relight"].append((spp, t, error(img)))
    # Time per sample, both at Mitsuba's middle level (a render's fixed costs amortised alike),
    # the best of `repeat` runs each, interleaved, so that a slow spell of a shared machine
    # falls on both alike (single timings here have moved by 1.3x between runs).
    middle = args.spp[len(args.spp) // 2]
    times = {"mitsuba": [], "relight": []}
    for k in range(args.repeat):
        times["mitsuba"].append(mc.render_mitsuba(d, middle, seed=k)[1])
        times["relight"].append(render_seconds(binary, path, middle, work)[1])
    per_sample = {name: min(t) / middle for name, t in times.items()}
    ours, theirs = shadow_rays_per_hit(scene)
    result = {"scene": path.name, "size": f"{w}×{h}", "hits": hits, "rows": rows, "e_ref": e_ref}
    target = dict((s, e) for s, _, e in rows["mitsuba"])[middle]
    for name, per_hit in (("mitsuba", theirs), ("relight", ours)):
        spps = [s for s, _, _ in rows[name]]
        c, a = fit(spps, [e for _, _, e in rows[name]])
        t = per_sample[name]
        result[name] = {
            "per_sample_ms": t * 1e3,
            "samples_per_s": w * h / t,
            "shadow_rays_per_s": w * h * hits * per_hit / t,
            "slope": a,
            "spp_at_target": spp_for(c, a, target),
            "time_at_target": t * spp_for(c, a, target),
        }
    result["target"] = target
    return result


def speed_only(scenes, args, binary, work):
    """Time per sample of Mitsuba and of relight (and of a baseline build), interleaved per
    scene so that a slow spell of the machine falls on all of them alike; best of `repeat`."""
    spp = args.spp[len(args.spp) // 2]
    builds = [("relight", binary)] + ([("baseline", mc.find_relight(args.baseline))] if args.baseline else [])
    print(f"time per sample at {spp} spp, best of {args.repeat}; Mitsuba {mc.mi.__version__} llvm_ad_rgb; "
          f"{os.cpu_count()} cores\n")
    # Each build's time with its BVH build; the current one's also without (Mitsuba's time
    # leaves its own out). Before / after compares the times with, as both builds report them.
    head = " | ".join(f"ms/spp {name}" for name, _ in builds)
    ratios = " | ".join(f"{name} / Mitsuba" for name, _ in builds)
    print(f"| scene | ms/spp Mitsuba | {head} | ms/spp relight without BVH build | {ratios} | "
          "relight without BVH build / Mitsuba |" + (" before / after |" if args.baseline else ""))
    print("|---" * (4 + 2 * len(builds) + (1 if args.baseline else 0)) + "|")
    for path in scenes:
        with open(path, "rb") as f:
            scene = tomllib.load(f)
        if scene.get("render", {}).get("max_bounces", 1) != 1:
            continue
        try:
            d, _, _ = mc.build_mitsuba_dict(scene, path.parent)
        except mc.Unsupported as e:
            print(f"| {path.name} | skipped: {e} |")
            continue
        mc.render_mitsuba(d, 1, seed=99)  # JIT compile
        times = {"mitsuba": [], "without": [], **{name: [] for name, _ in builds}}
        for k in range(args.repeat):
            times["mitsuba"].append(mc.render_mitsuba(d, spp, seed=k)[1])
            for name, b in builds:
                _, t, bvh = relight_render(b, path, spp, work)
                times[name].append(t)
                if name == "relight":
                    times["without"].append(t - (bvh or 0.0))
        best = {name: min(t) / spp * 1e3 for name, t in times.items()}
        cells = " | ".join(f"{best[name]:.2f}" for name, _ in builds)
        rel = " | ".join(f"{best[name] / best['mitsuba']:.2f}×" for name, _ in builds)
        tail = f" {best['baseline'] / best['relight']:.2f}× |" if args.baseline else ""
        print(f"| {path.name} | {best['mitsuba']:.2f} | {cells} | {best['without']:.2f} | {rel} | "
              f"{best['without'] / best['mitsuba']:.2f}× |{tail}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenes", nargs="*", type=Path)
    ap.add_argument("--spp", type=int, nargs="+", default=[16, 64, 256])
    ap.add_argument("--relight-spp", type=int, nargs="+", default=[1, 4, 16])
    ap.add_argument("--reference-spp", type=int, default=4096)
    ap.add_argument("--binary", default=None)
    ap.add_argument("--baseline", default=None, metavar="BINARY",
                    help="also time this relight binary (an older build), in the same run")
    ap.add_argument("--speed-only", action="store_true",
                    help="time per sample only (no reference, no errors): both renderers at "
                         "the middle --spp level, best of --repeat runs each")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs per timing of time per sample, the best kept (both modes)")
    args = ap.parse_args(argv)
    find_libllvm()
    mc.init_mitsuba("llvm_ad_rgb")
    binary = mc.find_relight(args.binary)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        scenes = args.scenes
        if not scenes:
            render_bench_scenes.main(work / "generated")
            scenes = sorted((TOOLS / "mitsuba_scenes").glob("*.toml")) + [
                work / "generated" / "big_mesh.toml", work / "generated" / "lights16.toml"]
        if args.speed_only:
            return speed_only(scenes, args, binary, work)
        print(f"Mitsuba {mc.mi.__version__} llvm_ad_rgb at {args.spp} spp against relight at {args.relight_spp} spp, reference "
              f"{args.reference_spp} spp × 2 seeds (Mitsuba llvm); {os.cpu_count()} cores\n")
        print("| scene | ms/spp relight | ms/spp Mitsuba | per-sample ratio | shadow rays/s relight | "
              "shadow rays/s Mitsuba | error slope r / M | time to Mitsuba's error at "
              f"{args.spp[len(args.spp) // 2]} spp: relight | Mitsuba | ratio |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for path in scenes:
            t = time.perf_counter()
            try:
                res = bench_scene(path, args, binary, work)
            except (mc.Unsupported, RuntimeError) as e:
                print(f"| {path.name} | skipped: {e} |")
                continue
            if res is None:
                print(f"| {path.name} | skipped: max_bounces > 1 (Mitsuba's path tracer is not comparable sample for sample) |")
                continue
            r, m = res["relight"], res["mitsuba"]
            print(f"| {res['scene']} | {r['per_sample_ms']:.2f} | {m['per_sample_ms']:.2f} | "
                  f"{r['per_sample_ms'] / m['per_sample_ms']:.2f}× | {r['shadow_rays_per_s'] / 1e6:.1f} M | "
                  f"{m['shadow_rays_per_s'] / 1e6:.1f} M | {r['slope']:.2f} / {m['slope']:.2f} | "
                  f"{r['time_at_target'] * 1e3:.1f} ms | {m['time_at_target'] * 1e3:.0f} ms | "
                  f"{r['time_at_target'] / m['time_at_target']:.2f}× |", flush=True)
            print(f"<!-- {res['scene']}: errors relight {[f'{e:.2e}' for _, _, e in res['rows']['relight']]} at {args.relight_spp} spp, "
                  f"Mitsuba {[f'{e:.2e}' for _, _, e in res['rows']['mitsuba']]} at {args.spp} spp, reference noise {res['e_ref']:.2e}; "
                  f"{time.perf_counter() - t:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()
