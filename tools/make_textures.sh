#!/usr/bin/env bash
# Regenerates the demo textures in assets/textures with OpenImageIO's oiiotool (deterministic:
# fixed noise seeds). Run from the repository root: bash tools/make_textures.sh
set -euo pipefail
out=assets/textures
mkdir -p "$out"
# Table top: warm two-tone checker with fine grain noise (texture at every scale, so parallax
# between views is measurable everywhere).
oiiotool --pattern checker:width=16:height=16:color1=0.55,0.36,0.20:color2=0.78,0.60,0.38 256x256 3 \
  --noise:type=gaussian:mean=0:stddev=0.06:seed=7 --blur 3x3 --clamp:min=0:max=1 \
  -d uint8 --colorconvert linear sRGB -o "$out/table_checker.png"
# Back wall: large cool checker with noise.
oiiotool --pattern checker:width=32:height=32:color1=0.20,0.30,0.45:color2=0.55,0.62,0.70 256x256 3 \
  --noise:type=gaussian:mean=0:stddev=0.05:seed=11 --clamp:min=0:max=1 \
  -d uint8 --colorconvert linear sRGB -o "$out/wall_checker.png"
