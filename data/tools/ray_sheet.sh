#!/usr/bin/env bash
# The contact sheet of docs/ray-scenes.md: every .ray file of ../shared/scenes/ray,
# rendered at 240x180 with its missing includes left out (--allow-missing), tiled
# 7 across in file order with OpenImageIO's oiiotool (Debian openimageio-tools).
# Run from the repository root after `cargo build --release`; writes
# docs/images/ray-scenes.png and prints the table rows of docs/ray-scenes.md.
set -euo pipefail
snell=$PWD/target/release/snell
shared=${1:-../shared/scenes/ray}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
i=0
tiles=()
while IFS= read -r f; do
  i=$((i + 1))
  rel=${f#"$shared"/}
  n=$(printf '%02d' "$i")
  if whole=$("$snell" render "$f" -o "$tmp/w.exr" --width 8 --height 6 -q 2>&1); then
    status="renders"
  else
    status="missing: $(echo "$whole" | sed -E 's/.*: cannot read ([^:]*): .*/\1/' | xargs basename)"
  fi
  start=$(date +%s.%N)
  "$snell" render "$f" -o "$tmp/$n.exr" --preview "$tmp/$n.png" --width 240 --height 180 --spp 4 \
    --allow-missing -q
  secs=$(echo "$(date +%s.%N) - $start" | bc)
  tiles+=("$tmp/$n.png")
  printf '| %s | `%s` | %s | %.2f |\n' "$n" "$rel" "$status" "$secs"
done < <(find "$shared" -name '*.ray' | LC_ALL=C sort)
oiiotool "${tiles[@]}" --mosaic:pad=4 7x5 -d uint8 -o docs/images/ray-scenes.png
echo "wrote docs/images/ray-scenes.png" >&2
