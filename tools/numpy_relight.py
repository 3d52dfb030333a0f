#!/usr/bin/env python3
"""Peer comparison for `cargo bench --bench relight`: the same weighted sum of a 1024² RGB f32
basis in numpy, for K = 9, 25 and 64. Prints the median time per relight and GB/s of basis read.

    python3 tools/numpy_relight.py            # needs numpy (pip install numpy)

Two numpy formulations: `np.tensordot` per channel over a (K, N, 3) basis (the weights differ per
channel), and `np.einsum('kpc,kc->pc')`. `cargo test` does not need this script.
"""
import time

import numpy as np

SIZE = 1024


def median_time(f, repeats=15):
    f()  # warm up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


def main():
    rng = np.random.default_rng(0)
    print(f"numpy {np.__version__}, {SIZE}x{SIZE} RGB float32")
    print("| K | tensordot ms | GB/s | einsum ms | GB/s |")
    print("|---|---|---|---|---|")
    for k in (9, 25, 64):
        basis = rng.random((k, SIZE * SIZE, 3), dtype=np.float32)
        weights = rng.random((k, 3), dtype=np.float32)
        out = np.empty((SIZE * SIZE, 3), dtype=np.float32)

        def tensordot():
            for c in range(3):
                out[:, c] = np.tensordot(weights[:, c], basis[:, :, c], axes=1)

        def einsum():
            np.einsum("kpc,kc->pc", basis, weights, out=out)

        gb = basis.nbytes / 1e9
        t1, t2 = median_time(tensordot), median_time(einsum)
        print(f"| {k} | {t1 * 1e3:.2f} | {gb / t1:.1f} | {t2 * 1e3:.2f} | {gb / t2:.1f} |")


if __name__ == "__main__":
    main()
