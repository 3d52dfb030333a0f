#!/bin/bash
# Measures sharded renders on this machine: a single render, then for n = 1, 2, 4, 8 shards
# the n shard processes run at once (each with all cores, competing for them as processes on
# one machine do), the same n shards one after another (what they cost in total: the
# per-process work, scene load, BVH and writing a full-size part, is paid n times), and the
# merge of the n parts. That the merged basis equals the single render is `tests/shards.rs`'s.
# Usage: tools/shard_scaling.sh [SCENE] [SPP]   (default scenes/subsurface.toml, 64 spp)
set -euo pipefail
scene=${1:-scenes/subsurface.toml}
spp=${2:-64}
relight=${RELIGHT:-target/release/relight}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
t0=$(now)
"$relight" render "$scene" --spp "$spp" -o "$work/whole.exr" > /dev/null
t1=$(now)
single=$(echo "$t1 - $t0" | bc)
echo "| shards | n processes at once | relative | one after another | relative | merge |"
echo "|---|---|---|---|---|---|"
printf "| single render | %.2f s | 1.00× | | | |\n" "$single"
for n in 1 2 4 8; do
    t0=$(now)
    for ((i = 0; i < n; i++)); do
        "$relight" render "$scene" --spp "$spp" --shard "$i/$n" -o "$work/part_${n}_$i.exr" > /dev/null &
    done
    wait
    t1=$(now)
    "$relight" merge "$work"/part_${n}_*.exr -o "$work/merged_$n.exr" > /dev/null
    t2=$(now)
    for ((i = 0; i < n; i++)); do
        "$relight" render "$scene" --spp "$spp" --shard "$i/$n" -o "$work/seq_${n}_$i.exr" > /dev/null
    done
    t3=$(now)
    render=$(echo "$t1 - $t0" | bc)
    merge=$(echo "$t2 - $t1" | bc)
    serial=$(echo "$t3 - $t2" | bc)
    printf "| %d | %.2f s | %.2f× | %.2f s | %.2f× | %.2f s |\n" "$n" "$render" \
        "$(echo "$render / $single" | bc -l)" "$serial" "$(echo "$serial / $single" | bc -l)" "$merge"
done
