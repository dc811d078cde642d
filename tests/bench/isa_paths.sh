#!/usr/bin/env bash
# Do the AVX2/FMA clones of the BVH walks (picked at run time) give the same bits as
# the baseline x86-64 code? Builds snell twice, as shipped and with the `portable`
# feature (baseline code only), renders every example scene and the SPD scenes (when
# ../shared is here) with both, and compares the EXRs byte for byte
# (SOURCE_DATE_EPOCH fixes the date and drops the render time). Then times the SPD
# traces of both, alternating, and prints the medians.
# Usage: tests/bench/isa_paths.sh [runs]   (default 5)
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-5}
grep -q avx2 /proc/cpuinfo || { echo "this CPU has no AVX2: both builds run the baseline code"; }
cargo build --release --quiet --target-dir target/isa-dispatch
cargo build --release --quiet --features portable --target-dir target/isa-portable
a=target/isa-dispatch/release/snell
b=target/isa-portable/release/snell
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export SOURCE_DATE_EPOCH=0
scenes=(data/scenes/*.toml)
spd=../shared/scenes/spd
[ -f "$spd/balls.nff" ] && scenes+=("$spd"/*.nff)
same=0
for s in "${scenes[@]}"; do
  args=(--width 160 --height 120 --quiet)
  case "$s" in *.nff) args=(--spd --quiet) ;; esac
  "$a" render "$s" "${args[@]}" -o "$out/a.exr"
  "$b" render "$s" "${args[@]}" -o "$out/b.exr"
  if cmp -s "$out/a.exr" "$out/b.exr"; then
    same=$((same + 1))
  else
    echo "DIFFERENT: $s"
  fi
done
echo "$same of ${#scenes[@]} scenes byte-identical between the AVX2/FMA and the baseline paths"
trace() { "$1" render "$2" --spd --threads 1 --quiet -o "$out/t.exr" --stats-json "$out/s.json"; python3 -c "import json,sys;print(json.load(open(sys.argv[1]))['trace_seconds'])" "$out/s.json"; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
if [ -f "$spd/balls.nff" ]; then
  for s in "$spd"/*.nff; do
    ta=(); tb=()
    for _ in $(seq "$runs"); do ta+=("$(trace "$a" "$s")"); tb+=("$(trace "$b" "$s")"); done
    ma=$(median "${ta[@]}"); mb=$(median "${tb[@]}")
    awk -v n="$(basename "$s" .nff)" -v a="$ma" -v b="$mb" 'BEGIN { printf "%-7s trace, 1 thread: dispatched %.3f s, baseline %.3f s, ratio %.3f\n", n, a, b, a / b }'
  done
fi
