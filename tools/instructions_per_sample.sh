#!/usr/bin/env bash
# Instructions per camera sample of a basis render, for comparing builds where wall-clock times
# are too noisy (this shared VM's run-to-run spread is ±15% and worse): cachegrind counts the
# instructions of a one-thread render at 16 spp and at 8 spp, and the difference over 8 · pixels
# leaves out loading, the BVH build and writing. Deterministic; ~50× slower than a render.
# With BRANCHES=1 it also simulates the branch predictor (cachegrind's own, a simple model of
# a real one) and prints mispredicted branches per sample: branchy code that a count of
# instructions flatters shows there.
#   usage: [BRANCHES=1] tools/instructions_per_sample.sh SCENE.toml RELIGHT_BINARY...
# Needs valgrind (apt-get install valgrind) and python3. valgrind runs no AVX-512, so on a host
# with it the default build (`-C target-cpu=native`) refuses to start under it: count builds
# made with RUSTFLAGS="-C target-cpu=x86-64-v3" (AVX2), which valgrind runs.
set -euo pipefail
scene=$1
shift
[ -f "$scene" ] || { echo "error: $scene: no such scene file" >&2; exit 2; }
pixels=$(python3 -c "import sys, tomllib; r = tomllib.load(open(sys.argv[1], 'rb'))['render']; print(r['width'] * r['height'])" "$scene")
branches=${BRANCHES:-0}
case $branches in
  0) sim=(--branch-sim=no) ;;
  1) sim=(--branch-sim=yes) ;;
  *) echo "error: BRANCHES=$branches: expected 0 or 1" >&2; exit 2 ;;
esac
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for binary in "$@"; do
  counts=()
  for spp in 8 16; do
    if ! log=$(RAYON_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=no "${sim[@]}" \
      --cachegrind-out-file=/dev/null "$binary" render "$scene" --spp "$spp" -o "$out/basis.exr" 2>&1); then
      echo "error: $binary render $scene --spp $spp failed: $(grep -v '^==' <<< "$log" | tail -n 1)" >&2
      if grep -q "which this CPU lacks" <<< "$log"; then
        # valgrind's virtual CPU has no AVX-512, so a build for an AVX-512 host refuses there.
        echo "hint: valgrind's CPU has no AVX-512; count a build made for x86-64-v3: RUSTFLAGS=\"-C target-cpu=x86-64-v3\" cargo build --release --target-dir target/v3" >&2
      fi
      exit 1
    fi
    counts+=("$(sed -n 's/.*I *refs: *//p' <<< "$log" | tr -d ,)")
    counts+=("$(sed -n 's/.*Mispredicts: *\([0-9,]*\).*/\1/p' <<< "$log" | tr -d , | grep . || echo 0)")
  done
  python3 -c "
import sys
a, ma, b, mb, n = map(int, sys.argv[1:6])
line = f'{sys.argv[6]}: {(b - a) / 8 / n:.1f} instructions per sample'
if sys.argv[7] == '1':
    line += f', {(mb - ma) / 8 / n:.2f} mispredicted branches per sample'
print(line)" "${counts[@]}" "$pixels" "$binary" "$branches"
done
