#!/usr/bin/env bash
# The cross-renderer regression set (issue 39; docs/estimator.md, "The cross-renderer set"): the 30
# scenes of tools/cross_renderer/scenes.json rendered by Blender Cycles and by prolit at draft, default
# and high, written as captures with ground truth for `prolit eval --captures`:
#   OUT/scenes/NAME/        cycles_scene.py's output (env.glb, prolit_scene.json, cycles/ views) and
#                           prolit's renders prolit-draft/, prolit-default/, prolit-high/ (frame folders)
#   OUT/captures/RENDERER/FAMILY/NAME/   RENDERER cycles | prolit-draft | prolit-default | prolit-high,
#                           FAMILY calm | busy: views, camera.json, truth.json, mask.png, depth.exr
#   OUT/scenes.csv          per scene: Cycles' seconds, the mask IoU between the renderers, and the
#                           PSNR of each prolit render's centre view against Cycles' (whole, object, rest)
# Then, with --eval MODEL_DIR, scores the model on each RENDERER/FAMILY folder into
# OUT/eval/RENDERER-FAMILY/ and prints one table.
#   bash tools/cross_renderer_set.sh OUT [--spp N] [--only NAME[,NAME...]] [--eval MODEL_DIR]
# --spp: Cycles samples per pixel (default 64, ~70 s a light field on 2 cores). Deterministic: the
# scene list, texture seeds and Cycles' seed (0) are committed; the same Blender gives the same set.
# Outside the default suite (needs Blender; Debian packages blender and python3-numpy, installed when
# missing). OUT is created, or reused only when it holds this script's marker.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tools/calibration/common.sh
. "$here/calibration/common.sh"
[ $# -ge 1 ] || { echo "usage: $0 OUT [--spp N] [--only NAME[,NAME...]] [--eval MODEL_DIR]" >&2; exit 2; }
out_arg=$1
shift
spp=64 only='' model=''
while [ $# -gt 0 ]; do
  case "$1" in
    --spp) spp=${2:?--spp needs a number}; shift 2 ;;
    --only) only=${2:?--only needs scene names}; shift 2 ;;
    --eval) model=${2:?--eval needs a model folder}; shift 2 ;;
    *) echo "cross_renderer_set: unknown option '$1'" >&2; exit 2 ;;
  esac
done
case "$spp" in '' | *[!0-9]*) echo "cross_renderer_set: --spp must be a positive integer, not '$spp'" >&2; exit 2 ;; esac
[ "$spp" -ge 1 ] && [ "$spp" -le 65536 ] || { echo "cross_renderer_set: --spp must be 1..65536, not $spp" >&2; exit 2; }
if [ -n "$model" ]; then
  case "$model" in /*) ;; *) model=$PWD/$model ;; esac
  [ -f "$model/model.json" ] && [ -f "$model/model.pt" ] ||
    { echo "cross_renderer_set: --eval $model is not a model folder (no model.json and model.pt in it)" >&2; exit 2; }
fi
list=$here/cross_renderer/scenes.json
names=$(/usr/bin/python3 -c 'import json,sys; print("\n".join(s["name"] + " " + s["texture"] for s in json.load(open(sys.argv[1]))["scenes"]))' "$list")
if [ -n "$only" ]; then
  picked=''
  for n in ${only//,/ }; do
    line=$(awk -v n="$n" '$1 == n' <<<"$names")
    [ -n "$line" ] || { echo "cross_renderer_set: --only: no scene '$n' in $list" >&2; exit 2; }
    picked+=$line$'\n'
  done
  names=${picked%$'\n'}
fi
# Only now, with every argument checked, is OUT made (or reused when it holds this script's marker).
out=$(cmp_out_dir "$out_arg" "" .cross_renderer_set) || exit 2
cd "$here/.."
for p in blender python3-numpy; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$p"
done
[ -x build/tools/prolit ] || bash tools/setup.sh demo
prolit=$PWD/build/tools/prolit
rm -rf "$out/assets"
"$prolit" assets --out "$out/assets" >/dev/null
csv=$out/scenes.csv
echo "scene,family,cycles_spp,cycles_seconds,mask_iou,psnr_draft_db,psnr_default_db,psnr_high_db,object_psnr_draft_db,object_psnr_default_db,object_psnr_high_db" >"$csv"
while read -r name family; do
  dir=$out/scenes/$name
  rm -rf "$dir"
  mkdir -p "$out/scenes"
  blender -b --factory-startup -noaudio --python-exit-code 1 --python tools/cross_renderer/cycles_scene.py -- \
    --scenes "$list" --name "$name" --assets "$out/assets" --out "$dir" --spp "$spp" >"$dir.log" 2>&1 ||
    { tail -20 "$dir.log" >&2; exit 1; }
  # Cycles' object index of the centre view as a 16-bit PNG holding the index itself.
  oiiotool "$dir/cycles/centre.exr" --ch ViewLayer.IndexOB.X --mulc 0.0000152590219 -d uint16 -o "$dir/cycles/index.png"
  psnrs='' objects=''
  for q in draft default high; do
    "$prolit" render "$dir/prolit_scene.json" --quality "$q" --out "$dir/prolit-$q" >"$dir/prolit-$q.log" 2>&1 ||
      { tail -20 "$dir/prolit-$q.log" >&2; exit 1; }
  done
  for q in draft default high; do
    split=$(bash tools/psnr_by_label.sh "$dir/cycles/view_r2_c2.png" "$dir/prolit-$q/view_r2_c2.png" "$dir/prolit-default/labels/view_r2_c2_segmentation.png")
    psnrs+=,$(awk '{print $2}' <<<"$split") objects+=,$(awk '{print $5}' <<<"$split")
  done
  iou=$(/usr/bin/python3 tools/cross_renderer/make_captures.py "$dir" "$out/captures" "$family" | awk '/^IOU/{print $2}')
  seconds=$(json_of "$dir/cycles_scene.json" render_seconds_total)
  echo "$name,$family,$spp,$seconds,$iou$psnrs$objects" >>"$csv"
  echo "$name: Cycles $seconds s, mask IoU $iou, PSNR vs Cycles draft/default/high${psnrs//,/ } dB" >&2
done <<<"$names"
[ -n "$model" ] || exit 0
rm -rf "$out/eval"
mkdir -p "$out/eval"
table=$out/eval/table.csv
echo "set,objects,adds_auc,adds_auc_ci95_low,adds_auc_ci95_high,adds_below_2cm,detections,matched,stage2_max_seconds_per_frame" >"$table"
for r in cycles prolit-draft prolit-default prolit-high; do
  for family in calm busy; do
    [ -d "$out/captures/$r/$family" ] || continue
    "$prolit" eval --captures "$out/captures/$r/$family" --stage1 "$model" --out "$out/eval/$r-$family" >"$out/eval/$r-$family.log" 2>&1 ||
      { tail -20 "$out/eval/$r-$family.log" >&2; exit 1; }
    /usr/bin/python3 - "$out/eval/$r-$family/report.json" "$r-$family" >>"$table" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
a, d = j["pose"]["all"], j["detection"]
ci = a["adds_auc_ci95"] or [float("nan"), float("nan")]
print("%s,%d,%.3f,%.3f,%.3f,%.3f,%d,%d,%.2f" % (sys.argv[2], a["instances"], a["adds_auc"], ci[0], ci[1], a["adds_below_2cm"],
                                              d["estimates"], d["matched"], j["stage2_max_seconds_per_frame"]))
PY
  done
done
column -s, -t "$table"
