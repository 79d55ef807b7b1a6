#!/usr/bin/env bash
# PSNR (8-bit sRGB images) of TEST against REF over all pixels, over the glass pixels (segmentation
# label > 0: transparent or boundary) and over the rest, and the "fireflies" of issue 14: pixels of
# TEST brighter than REF by more than 0.25 (of 1) in some sRGB channel; as quoted in docs/performance.md.
# Usage: tools/psnr_by_label.sh REF.png TEST.png SEGMENTATION.png   (needs oiiotool and python3)
set -eu
[ $# -eq 3 ] || { echo "usage: $0 REF.png TEST.png SEGMENTATION.png" >&2; exit 2; }
ref=$1 test=$2 seg=$3
for f in "$ref" "$test" "$seg"; do [ -f "$f" ] || { echo "$f: not a file" >&2; exit 2; }; done
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
oiiotool "$seg" --mulc 255 --clamp:min=0:max=1 -d float -o "$d/m.exr"
oiiotool "$d/m.exr" --mulc -1 --addc 1 -o "$d/inv.exr"
share=$(oiiotool --stats "$d/m.exr" 2>&1 | awk '/Stats Avg/{print $3; exit}')
rms() { oiiotool "$1" "$2" --diff 2>&1 | awk '/RMS error/{print $NF; exit}'; }
masked() { oiiotool "$1" -ch R,G,B "$2" --ch 0,0,0 --mul -o "$3"; }
masked "$ref" "$d/m.exr" "$d/rg.exr"
masked "$test" "$d/m.exr" "$d/tg.exr"
masked "$ref" "$d/inv.exr" "$d/ro.exr"
masked "$test" "$d/inv.exr" "$d/to.exr"
fireflies=$(oiiotool "$test" "$ref" --sub --rangecheck -1,-1,-1 0.25,0.25,0.25 2>&1 | awk '$2 == ">" {print $1; exit}')
python3 - "$(rms "$ref" "$test")" "$(rms "$d/rg.exr" "$d/tg.exr")" "$(rms "$d/ro.exr" "$d/to.exr")" "$share" "$fireflies" <<'PY'
import math, sys
rms_all, rms_glass, rms_off, share = map(float, sys.argv[1:5])
fireflies = int(sys.argv[5])
psnr = lambda mse: 10 * math.log10(1 / mse) if mse > 0 else 99.0
glass = psnr(rms_glass ** 2 / share) if share > 0 else float("nan")
off = psnr(rms_off ** 2 / (1 - share)) if share < 1 else float("nan")
print(f"all {psnr(rms_all ** 2):.2f} dB  glass {glass:.2f} dB ({100 * share:.1f}% of pixels)  off-glass {off:.2f} dB  fireflies {fireflies} px")
PY
