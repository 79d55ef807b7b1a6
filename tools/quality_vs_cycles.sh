#!/usr/bin/env bash
# PSNR against time per light field for prolit's --quality presets and for Blender Cycles, on one of the
# two comparison scenes, measured in the same run on this machine:
#   - lf_scene (default): the peer's scene as it is (../shared/bench/blender/lf_scene.py: wine cup,
#     textured floor and wall, 8-bit sRGB textures as Cycles reads them);
#   - second_scene: issue 14's second scene (tools/calibration/cycles_case.py: the jar, a red box seen
#     through it, a plain green-grey wall, the light moved, warmer and stronger, a warm world), with the
#     floor texture given to Cycles as linear floats (prolit's texture rule, so no texture offset);
#   - reference: Cycles' centre view at 1,024 spp; Cycles: the centre view at 2..128 spp; a light field
#     is 25 such renders (Cycles renders views one by one, with nothing shared), so its time per light
#     field is 25 x the view's render time;
#   - prolit: each configuration (the presets and a few settings beside them, listed below) renders
#     the whole light field (25 views, labels) twice; the faster run's own
#     time counts, and PSNR is that of its centre view, over the whole image and over the glass and
#     the other pixels (tools/psnr_by_label.sh with prolit's own segmentation).
# Writes OUT/quality_vs_cycles.csv and the plot OUT/quality_vs_cycles.png (docs/quality-vs-time.png
# and docs/quality-vs-time-second.png are two), and prints the table docs/performance.md quotes.
# Outside the default suite (needs Blender).
#   bash tools/quality_vs_cycles.sh [OUT] [lf_scene|second_scene]
# Needs the Debian packages blender, python3-numpy, python3-matplotlib (installed when missing).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tools/calibration/common.sh
. "$here/calibration/common.sh"
out=$(cmp_out_dir "${1:-}" /tmp/prolit-quality-vs-cycles .quality_vs_cycles) || exit 2
cd "$here/.."
scene=${2:-lf_scene}
case "$scene" in lf_scene | second_scene) ;; *) echo "quality_vs_cycles: the scene must be lf_scene or second_scene, not '$scene'" >&2; exit 2 ;; esac
peer=../shared/bench/blender/lf_scene.py
[ -f "$peer" ] || { echo "quality_vs_cycles: the peer scene $peer is missing" >&2; exit 2; }
for p in blender python3-numpy python3-matplotlib; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$p"
done
[ -x build/tools/prolit ] || bash tools/setup.sh demo
mkdir -p "$out"
blend() { blender -b --factory-startup -noaudio --python-exit-code 1 --python "$peer" -- "$@"; }
timing() { grep '^TIMING ' | sed 's/^TIMING //' | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["render_views_only_s"])'; }
# second_scene's Cycles centre view at SPP with Cycles seed SEED into DIR/second_scene_float.png; prints
# the render's seconds. The reference and the curve use different seeds, as for lf_scene, so that a
# low-spp render is not a prefix of the reference's own sample sequence.
second() {
  CAL_CASE=second_scene CAL_OUT="$3" CAL_SPP="$1" CAL_TEXTURES=float blender -b --factory-startup -noaudio --python-exit-code 1 \
    --python "$peer" --python tools/calibration/cycles_case.py -- --views 0 --no-export --jar --seed "$2" --out "$3/peer" >"$3.log" 2>&1 ||
    { tail -20 "$3.log" >&2; exit 1; }
  json_of "$3/second_scene.json" render_seconds float
}
if [ "$scene" = lf_scene ]; then
  blend --views 0 --out "$out/export" >/dev/null
  blend --views 1 --spp 1024 --seed 0 --no-export --out "$out/ref1024" >/dev/null
  ref=$out/ref1024/view_r2_c2.png glb=scene.glb world='[0.35, 0.40, 0.50]'
else
  second 1024 0 "$out/export" >/dev/null
  ref=$out/export/second_scene_float.png glb=second_scene.glb world=$(json_of "$out/export/second_scene.json" world_rgb)
fi
write_prolit_scene "$out/export/prolit_scene.json" "$glb" "$world"
csv=$out/quality_vs_cycles.csv
echo "renderer,setting,seconds_per_light_field,psnr_db,psnr_glass_db,psnr_off_glass_db" >"$csv"
# PSNR over the glass and the other pixels ("GLASS,OFF"), split by prolit's exact segmentation of the
# centre view (the same camera and geometry for both renderers).
by_label() { bash tools/psnr_by_label.sh "$ref" "$1" "$out/prolit-default/labels/view_r2_c2_segmentation.png" | awk '{print $5 "," $11}'; }
# prolit: the presets, the default preset without view sharing (what it was until 2026-12-24), and the one
# setting that takes every view of both scenes to 35 dB (tools/lightfield_vs_cycles.sh). NAME|DIR|OPTIONS.
# The default first: its segmentation splits every render's PSNR (by_label).
configs=(
  "--quality default|default|--quality default"
  "--quality draft|draft|--quality draft"
  "--quality default --view-sharing off|default-unshared|--quality default --view-sharing off"
  "--quality default --spp 4 --glass-spp 16|default-4-16|--quality default --spp 4 --glass-spp 16"
  "--quality high|high|--quality high"
)
for c in "${configs[@]}"; do
  name=${c%%|*} rest=${c#*|}
  dir=$out/prolit-${rest%%|*} opts=${rest#*|}
  # shellcheck disable=SC2086 # opts is a list of options
  best=$(faster_render_seconds "$dir" "$out/export/prolit_scene.json" $opts)
  split=$(by_label "$dir/view_r2_c2.png")
  echo "prolit,$name,$best,$(psnr "$dir/view_r2_c2.png" "$ref"),$split" >>"$csv"
done
for spp in 2 4 8 16 32 64 128; do
  if [ "$scene" = lf_scene ]; then
    s=$(blend --views 1 --spp "$spp" --seed 1 --no-export --out "$out/cycles$spp" | timing)
    img=$out/cycles$spp/view_r2_c2.png
  else
    s=$(second "$spp" 1 "$out/cycles$spp")
    img=$out/cycles$spp/second_scene_float.png
  fi
  split=$(by_label "$img")
  echo "cycles,$spp spp,$(/usr/bin/python3 -c "print(25 * $s)"),$(psnr "$img" "$ref"),$split" >>"$csv"
done
column -s, -t "$csv"
/usr/bin/python3 - "$csv" "$out/quality_vs_cycles.png" "$scene" <<'PY'
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = list(csv.DictReader(open(sys.argv[1])))
fig, ax = plt.subplots(figsize=(8.8, 4.2), dpi=120)
cyc = [r for r in rows if r["renderer"] == "cycles"]
ax.plot([float(r["seconds_per_light_field"]) for r in cyc], [float(r["psnr_db"]) for r in cyc], "o-", color="tab:gray",
        label="Blender Cycles 3.4 (25 x one view)")
for r in cyc:
    ax.annotate(r["setting"], (float(r["seconds_per_light_field"]), float(r["psnr_db"])), textcoords="offset points", xytext=(4, -10),
                fontsize=7, color="tab:gray")
for r in rows:
    if r["renderer"] == "prolit":
        ax.plot(float(r["seconds_per_light_field"]), float(r["psnr_db"]), "s", markersize=8, label="prolit " + r["setting"])
ax.axhline(33, color="tab:red", lw=0.8, ls="--", label="issue 14 target, whole image (33 dB)")
ax.set_xscale("log")
ax.set_xlabel("seconds per light field (25 views of 224x224), 2 cores")
ax.set_ylabel("PSNR of the centre view vs Cycles 1,024 spp (dB)")
ax.set_title(sys.argv[3] + ": quality against time", fontsize=10)
ax.grid(True, which="both", lw=0.3)
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
fig.tight_layout()
fig.savefig(sys.argv[2])
PY
echo "plot: $out/quality_vs_cycles.png"
