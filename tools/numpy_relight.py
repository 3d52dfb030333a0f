#!/usr/bin/env python3
"""The numpy peer of the relight kernel: the same weighted sum of a 1024² RGB f32 basis, for
K = 9, 25 and 64, in every formulation a numpy user would write, labelled:

- `planar`: the basis kept channel-major, a contiguous (3, K, N) array, relit by three
  `w[c] @ B[c]` products: OpenBLAS `sgemv` over contiguous rows, numpy at its best;
- `sdot`: `np.dot` of two halves of the same bytes (OpenBLAS `sdot`), a reader, not a relight;
- `tensordot`: per channel over a (K, N, 3) basis (numpy copies the strided channel views);
- `einsum`: `np.einsum('kpc,kc->pc')` over the same (K, N, 3) basis.

    python3 tools/numpy_relight.py              # numpy alone (pip install numpy)
    python3 tools/numpy_relight.py --kernel     # numpy, then `cargo bench --bench relight`
                                                #   in the same run, side by side
    python3 tools/numpy_relight.py --kernel --passes 3   # numpy and the bench alternated

With `--kernel` the script runs the Rust bench between numpy passes (`--passes N`: N bench
passes, each between two numpy passes; 1 unless given) and prints, per K, the best numpy
formulation against the f32 / f16 / rank-K/4 kernels and the bandwidth limit that the bench
measures (its fastest reader), with ratios. Each side counts its best pass: numpy's fastest
time over its passes, each kernel's fastest median over the bench's passes and the fastest
reader over them as the limit, so that a slow spell of the machine during one pass (on a
shared host memory bandwidth has moved by a third between passes minutes apart) counts
against neither. A second table shows every pass. Both sides read a 1 GiB buffer before each
timed call, so every relight starts from DRAM.

`OPENBLAS_CORETYPE` and `OPENBLAS_L2_SIZE` are removed from the environment before numpy loads
OpenBLAS: set on some machines for old OpenBLAS builds, they slow a current one. numpy asks the
kernel for transparent huge pages on large arrays, as the relight library does for its basis.
`cargo test` does not need this script.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

for variable in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE"):
    os.environ.pop(variable, None)

import numpy as np  # noqa: E402  (after the environment is cleaned)

SIZE = 1024
KS = (9, 25, 64)
REPEATS = 25


# Read through before each timed call, as `cargo bench --bench relight` does, so that every
# formulation starts from DRAM (1 GiB: more than every cache of the machine).
EVICT = np.ones(256 << 20, dtype=np.float32)


def evict():
    EVICT[::16].sum()  # one float per 64-byte cache line


def median_time(f, repeats=REPEATS):
    f()  # warm up
    f()
    times = []
    for _ in range(repeats):
        evict()
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


def measure_numpy():
    """{K: {formulation: median seconds}}; the basis bytes are 12·K·N either way."""
    rng = np.random.default_rng(0)
    n = SIZE * SIZE
    results = {}
    for k in KS:
        planar = rng.random((3, k, n), dtype=np.float32)
        weights = rng.random((3, k), dtype=np.float32)
        out = np.empty((3, n), dtype=np.float32)

        def planar_sgemv():
            for c in range(3):
                np.matmul(weights[c], planar[c], out=out[c])

        flat = planar.reshape(-1)
        half = flat.size // 2
        first, second = flat[:half], flat[half : 2 * half]

        def sdot():
            return np.dot(first, second)

        times = {"planar": median_time(planar_sgemv), "sdot": median_time(sdot)}
        del planar, flat, first, second
        interleaved = rng.random((k, n, 3), dtype=np.float32)
        wkc = weights.T.copy()
        out_pc = np.empty((n, 3), dtype=np.float32)

        def tensordot():
            for c in range(3):
                out_pc[:, c] = np.tensordot(wkc[:, c], interleaved[:, :, c], axes=1)

        def einsum():
            np.einsum("kpc,kc->pc", interleaved, wkc, out=out_pc)

        times["tensordot"] = median_time(tensordot, 7)
        times["einsum"] = median_time(einsum, 7)
        results[k] = times
    return results


def print_numpy(results):
    print(f"numpy {np.__version__}, {SIZE}x{SIZE} RGB float32, median of {REPEATS}")
    print("| K | formulation | ms | GB/s |")
    print("|---|---|---|---|")
    for k, times in results.items():
        gb = 12 * k * SIZE * SIZE / 1e9
        for name, t in times.items():
            print(f"| {k} | {name} | {t * 1e3:.2f} | {gb / t:.1f} |")


def run_kernel_bench():
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "relight.json")
        subprocess.run(
            ["cargo", "bench", "--bench", "relight", "--", "--only", "kernel", "--json", path],
            check=True,
            stdout=sys.stderr,
        )
        with open(path) as f:
            return json.load(f)


def print_side_by_side(numpy_runs, bench_runs):
    print("\nSide by side, same run, each side's best pass (ms; GB/s of the bytes each reads;")
    print("× numpy = numpy's time / the kernel's; of limit = GB/s / the fastest reader):")
    print("| K | limit GB/s | numpy planar | f32 kernel | f16 kernel | rank K/4 |")
    print("|---|---|---|---|---|---|")
    for k in KS:
        best = min(min(run[k]["planar"], run[k]["einsum"], run[k]["tensordot"]) for run in numpy_runs)
        passes = [kernel_rows(records, k) for records in bench_runs]
        limit = max(rows["f32"]["limit_gb_s"] for rows in passes)
        gb = 12 * k * SIZE * SIZE / 1e9
        cells = []
        for name in ("f32", "f16", "rank_K/4"):
            ms = min(rows[name]["median_ms"] for rows in passes)
            rate = passes[0][name]["bytes"] / ms / 1e6
            cells.append(f"{ms:.2f} ms, {rate:.1f} GB/s, {rate / limit:.2f} of limit, {best * 1e3 / ms:.2f}× numpy")
        print(f"| {k} | {limit:.1f} | {best * 1e3:.2f} ms, {gb / best:.1f} GB/s, {gb / best / limit:.2f} of limit | " + " | ".join(cells) + " |")
    print("\nEvery pass, in the order run (numpy planar ms; the bench's limit GB/s and f32 ms):")
    print("| K | " + " | ".join(
        f"numpy {i + 1} | bench {i + 1}" for i in range(len(bench_runs))) + f" | numpy {len(numpy_runs)} |")
    print("|---|" + "---|" * (2 * len(bench_runs) + 1))
    for k in KS:
        cells = []
        for i, records in enumerate(bench_runs):
            rows = kernel_rows(records, k)
            cells.append(f"{numpy_runs[i][k]['planar'] * 1e3:.2f}")
            cells.append(f"{rows['f32']['limit_gb_s']:.1f} GB/s, {rows['f32']['median_ms']:.2f}")
        cells.append(f"{numpy_runs[-1][k]['planar'] * 1e3:.2f}")
        print(f"| {k} | " + " | ".join(cells) + " |")


def kernel_rows(records, k):
    """The bench's rows of the 1024² basis with K terms, by variant (the kernel table's records;
    the other tables' have no size and K)."""
    return {
        r["variant"]: r
        for r in records
        if r.get("size") == SIZE and r.get("k") == k and "bytes" in r
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kernel", action="store_true",
                    help="also run `cargo bench --bench relight` between numpy passes, side by side")
    ap.add_argument("--passes", type=int, default=1, metavar="N",
                    help="with --kernel: N bench passes, each between two numpy passes (default 1)")
    args = ap.parse_args()
    if args.passes < 1:
        ap.error("--passes needs a whole number of passes, at least 1")
    with_kernel, passes = args.kernel, args.passes
    numpy_runs = [measure_numpy()]
    print_numpy(numpy_runs[0])
    if not with_kernel:
        return
    bench_runs = []
    for n in range(passes):
        bench_runs.append(run_kernel_bench())
        numpy_runs.append(measure_numpy())
        print(f"\nnumpy again, after kernel bench {n + 1} of {passes}:")
        print_numpy(numpy_runs[-1])
    print_side_by_side(numpy_runs, bench_runs)


if __name__ == "__main__":
    main()
