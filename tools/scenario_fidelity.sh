#!/usr/bin/env bash
# Fidelity of the quality presets on scenario frames, one per environment (issue 14): each frame's
# centre view rendered with the path integrator at REF_SPP (the converged reference) and with
# --quality draft, default and high (whole light fields, scored on their centre view); prints PSNR
# over the image, the glass and the rest, the fireflies (pixels brighter than the reference by > 0.25
# in sRGB) and the render time of the light field, for the
# table in docs/performance.md. Outside the default suite (minutes).
#   bash tools/scenario_fidelity.sh [OUT] [REF_SPP]     (defaults /tmp/prolit-scenario-fidelity, 1024)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tools/calibration/common.sh
. "$here/calibration/common.sh"
out=$(cmp_out_dir "${1:-}" /tmp/prolit-scenario-fidelity .scenario_fidelity) || exit 2
cd "$here/.."
ref_spp=${2:-1024}
case "$ref_spp" in '' | *[!0-9]*) echo "scenario_fidelity: REF_SPP must be a positive integer, not '$ref_spp'" >&2; exit 2 ;; esac
[ -x build/tools/prolit ] || bash tools/setup.sh demo
scn=scenes/scenarios/prolit.json
mkdir -p "$out"
# The render's own time from its "sample seed S frame K (...): 1 views in T s" line.
seconds() { awk '/^sample seed/{for (i = 1; i <= NF; ++i) if ($i == "in") print $(i + 1)}'; }
# name seed frame: the temple, forest and room frames of the 2026-12-17 table (the sampler picks the
# environment from the seed and frame; the name is what it picked there).
for case in "temple 31 8" "forest 31 16" "room 1 3"; do
  set -- $case
  name=$1 seed=$2 frame=$3
  ref=$out/$name-ref$ref_spp
  if [ ! -f "$ref/view_r0_c0.png" ]; then
    rm -rf "$ref"
    ./build/tools/prolit render --scenario "$scn" --seed "$seed" --frame "$frame" --centre-view-only --integrator path \
      --spp "$ref_spp" --out "$ref" >"$ref.log"
  fi
  # The presets render the whole light field (view sharing needs the other views; a centre view
  # rendered alone has none to share) and are scored on its centre view, view_r2_c2, which has the
  # reference's geometry (the centre view of the rig has no offset and no principal-point shift).
  for q in draft default high; do
    rm -rf "$out/$name-$q"
    s=$(./build/tools/prolit render --scenario "$scn" --seed "$seed" --frame "$frame" --quality "$q" \
      --out "$out/$name-$q" | seconds)
    echo "$name $seed/$frame $q: $s s per light field  $(bash tools/psnr_by_label.sh "$ref/view_r0_c0.png" "$out/$name-$q/view_r2_c2.png" \
      "$ref/labels/view_r0_c0_segmentation.png")"
  done
done
