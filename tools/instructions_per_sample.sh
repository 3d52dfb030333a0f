#!/usr/bin/env bash
# Instructions per camera sample of a basis render, for comparing builds where wall-clock times
# are too noisy (this shared VM's run-to-run spread is ±15% and worse): cachegrind counts the
# instructions of a one-thread render at 16 spp and at 8 spp, and the difference over 8 · pixels
# leaves out loading, the BVH build and writing. Deterministic; ~50× slower than a render.
#   usage: tools/instructions_per_sample.sh SCENE.toml RELIGHT_BINARY...
# Needs valgrind (apt-get install valgrind) and python3.
set -euo pipefail
scene=$1
shift
pixels=$(python3 -c "import sys, tomllib; r = tomllib.load(open(sys.argv[1], 'rb'))['render']; print(r['width'] * r['height'])" "$scene")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for binary in "$@"; do
  counts=()
  for spp in 8 16; do
    counts+=("$(RAYON_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=no \
      --cachegrind-out-file=/dev/null "$binary" render "$scene" --spp "$spp" -o "$out/basis.exr" 2>&1 |
      sed -n 's/.*I *refs: *//p' | tr -d ,)")
  done
  python3 -c "import sys; a, b, n = map(int, sys.argv[1:4]); print(f'{sys.argv[4]}: {(b - a) / 8 / n:.1f} instructions per sample')" \
    "${counts[0]}" "${counts[1]}" "$pixels" "$binary"
done
