#!/usr/bin/env bash
# Does a relight binary start, or refuse with its one line, on CPUs older than the one that
# built it? Each binary runs `--version` under QEMU's user-mode emulation of each CPU model;
# "starts", "refuses" (exit 1 and the error line), or "FAULTS" (an illegal instruction before
# the check could tell: the check in src/cpu.rs used an instruction that CPU lacks).
#
#   apt-get install qemu-user
#   tools/cpu_check.sh target/release/relight [more binaries] [-- Haswell Westmere ...]
#
# Default models: Haswell (AVX2, no AVX-512), Westmere (SSE4.2, no AVX), qemu64 (the x86-64
# baseline). QEMU 7.2's TCG runs AVX2 but no AVX-512.
set -uo pipefail
binaries=() models=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; models=("$@"); break; fi
  binaries+=("$1"); shift
done
[ ${#models[@]} -gt 0 ] || models=(Haswell Westmere qemu64)
[ ${#binaries[@]} -gt 0 ] || { echo "usage: $0 BINARY... [-- CPU...]" >&2; exit 2; }
command -v qemu-x86_64 >/dev/null || { echo "qemu-x86_64 not found (apt-get install qemu-user)" >&2; exit 2; }
status=0
for b in "${binaries[@]}"; do
  if [ ! -x "$b" ]; then echo "$b: not an executable file" >&2; status=2; continue; fi
  for m in "${models[@]}"; do
    out=$(qemu-x86_64 -cpu "$m" "$b" --version 2>&1)
    rc=$?
    out=$(grep -v "TCG doesn't support" <<<"$out")
    case $rc in
      0) verdict="starts" ;;
      1) if grep -q "^error: this relight was built for a CPU with" <<<"$out"; then
           verdict="refuses: ${out#error: this relight was built for a CPU with }"
           verdict="${verdict%%, which*} missing"
         else verdict="exit 1: $out"; status=1; fi ;;
      *) verdict="FAULTS (exit $rc)"; status=1 ;;
    esac
    printf '%-40s %-10s %s\n' "$b" "$m" "$verdict"
  done
done
exit $status
