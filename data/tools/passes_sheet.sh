#!/usr/bin/env bash
# The contact sheet of docs/output.md: one render's passes side by side, with
# OpenImageIO's oiiotool (Debian openimageio-tools). Run from the repository root
# after `cargo build --release`; writes docs/images/passes.png.
set -euo pipefail
snell=target/release/snell
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$snell" render data/scenes/room.toml -o "$tmp/p.exr" --width 320 --height 240 --spp 16 \
  --filter gaussian --aov all --cryptomatte -q
# Each tile: a pass made displayable (sRGB-encoded, clamped). Order: beauty, Z, N,
# albedo (top row); objectId, reflect, refract, CryptoObject rank 0 coverage.
tile() { # name, oiiotool steps...
  local name=$1; shift
  oiiotool "$tmp/p.exr" "$@" --clamp:min=0:max=1 --ch R,G,B --colorconvert linear sRGB \
    -d uint8 -o "$tmp/$name.png"
}
tile beauty --ch R,G,B
tile Z --ch Z,Z,Z --divc 12 --chnames R,G,B
tile N --ch N.X,N.Y,N.Z --mulc 0.5 --addc 0.5 --chnames R,G,B --colorconvert sRGB linear
tile albedo --ch albedo.R,albedo.G,albedo.B --chnames R,G,B
tile objectId --ch objectId.X,objectId.X,objectId.X --divc 12 --chnames R,G,B --colorconvert sRGB linear
tile reflect --ch reflect.R,reflect.G,reflect.B --chnames R,G,B
tile refract --ch refract.R,refract.G,refract.B --chnames R,G,B
tile CryptoObject --ch CryptoObject00.G,CryptoObject00.G,CryptoObject00.G --chnames R,G,B
oiiotool "$tmp"/{beauty,Z,N,albedo,objectId,reflect,refract,CryptoObject}.png --mosaic:pad=4 4x2 \
  -d uint8 -o docs/images/passes.png
echo "wrote docs/images/passes.png"
