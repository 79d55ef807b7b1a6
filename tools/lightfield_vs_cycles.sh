#!/usr/bin/env bash
# Issue 14's whole-light-field targets, measured against Blender Cycles in one run on this machine:
#   - every view's PSNR, not only the centre view's: Cycles 1,024-spp references of the centre view and
#     the four corner views (the views furthest from the centre, where the cache, placed from the centre
#     view, and the parallax are put to the hardest test), and prolit's renders of the whole light field
#     (25 views, labels of every view) scored on each of those five views, over the image and over the
#     glass (tools/psnr_by_label.sh with that view's own segmentation);
#   - the time to a light field at 35 dB: the Cycles spp that reaches 35 dB on the centre view is
#     interpolated (linearly in log spp) between single-view renders at 16..64 spp and rounded up;
#     Cycles then renders the 25 views at that spp one after the other in one process (its data kept
#     between them, as lf_scene.py renders a light field), and the sum of their render times is its
#     time per light field (its five views are scored too); prolit's time is its own 'rendered ... in
#     S s' of the whole light field (the faster of two runs).
# Scenes as tools/quality_vs_cycles.sh: lf_scene (the peer's scene; Cycles' full_scene case of
# tools/calibration/cycles_case.py, 8-bit textures as Cycles reads them), lf_scene_float (the same
# scene with the texels given to Cycles as linear floats: prolit's texels, so that the two renderers
# converge to the same image; with the 8-bit rule they stay 37.6 dB apart, docs/performance.md) or
# second_scene (the jar, a red box seen through it; float textures). Configurations: the path integrator at several spp (unbiased),
# and the dataset integrator with the irradiance cache shared by the 25 views (biased: see
# docs/rendering.md) at the default and high presets and in between (spp powers of two: the sampler's
# points are best stratified there, 6 spp measured far below 8, little above 4), with view sharing
# (the presets' setting since 2026-12-24) and without it ("unshared": the settings measured before).
# Writes OUT/lightfield_vs_cycles.csv (one row per configuration and view) and prints a summary: per
# configuration the seconds per light field, the lowest PSNR over the five views (all / glass), and its
# ratio to Cycles' time for 35 dB. Cycles' renders (references in OUT/ref, the curve in OUT/cyclesN) are
# kept and reused by a second run (delete them to render them again). Outside the default suite (needs Blender; ~25 min per scene).
#   bash tools/lightfield_vs_cycles.sh [OUT] [lf_scene|lf_scene_float|second_scene]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tools/calibration/common.sh
. "$here/calibration/common.sh"
out=$(cmp_out_dir "${1:-}" /tmp/prolit-lightfield-vs-cycles .lightfield_vs_cycles) || exit 2
cd "$here/.."
scene=${2:-lf_scene}
case "$scene" in
  lf_scene) cal_case=full_scene textures=byte ;;
  lf_scene_float) cal_case=full_scene textures=float ;;
  second_scene) cal_case=second_scene textures=float ;;
  *) echo "lightfield_vs_cycles: the scene must be lf_scene, lf_scene_float or second_scene, not '$scene'" >&2; exit 2 ;;
esac
peer=../shared/bench/blender/lf_scene.py
[ -f "$peer" ] || { echo "lightfield_vs_cycles: the peer scene $peer is missing" >&2; exit 2; }
for p in blender python3-numpy; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$p"
done
[ -x build/tools/prolit ] || bash tools/setup.sh demo
mkdir -p "$out/ref"
views="view_r2_c2 view_r0_c0 view_r0_c4 view_r4_c0 view_r4_c4"
jar=()
[ "$scene" = second_scene ] && jar=(--jar)
# cycles SPP SEED VIEW DIR: Cycles' render of VIEW into DIR/CASE_TEXTURES[_VIEW].png; prints its seconds.
cycles() {
  CAL_CASE=$cal_case CAL_OUT="$4" CAL_SPP="$1" CAL_TEXTURES=$textures CAL_VIEW="$3" blender -b --factory-startup -noaudio \
    --python-exit-code 1 --python "$peer" --python tools/calibration/cycles_case.py -- --views 0 --no-export "${jar[@]}" --seed "$2" \
    --out "$4/peer" >"$4.log" 2>&1 || { tail -20 "$4.log" >&2; exit 1; }
  local tag=
  [ "$3" = view_r2_c2 ] || tag=_$3
  json_of "$4/${cal_case}${tag}.json" render_seconds "$textures"
}
cycles_png() { if [ "$2" = view_r2_c2 ]; then echo "$1/${cal_case}_${textures}.png"; else echo "$1/${cal_case}_${textures}_$2.png"; fi; }
for v in $views; do
  [ -f "$out/ref/$v.png" ] && continue
  cycles 1024 0 "$v" "$out/ref/$v" >/dev/null
  cp "$(cycles_png "$out/ref/$v" "$v")" "$out/ref/$v.png"
done
glb=$out/ref/view_r2_c2/$cal_case.glb
world=$(json_of "$out/ref/view_r2_c2/$cal_case.json" world_rgb)
write_prolit_scene "$out/prolit_scene.json" "$glb" "$world"
csv=$out/lightfield_vs_cycles.csv
echo "renderer,setting,seconds_per_light_field,view,psnr_db,psnr_glass_db" >"$csv"
# Cycles: the centre view at each spp (seed 1: a low-spp render is not a prefix of the reference's samples).
for spp in 16 24 32 48 64; do
  [ -f "$out/cycles$spp.seconds" ] || cycles "$spp" 1 view_r2_c2 "$out/cycles$spp" >"$out/cycles$spp.seconds"
  s=$(cat "$out/cycles$spp.seconds")
  img=$(cycles_png "$out/cycles$spp" view_r2_c2)
  echo "cycles,$spp spp,$(/usr/bin/python3 -c "print(25 * $s)"),view_r2_c2,$(psnr "$img" "$out/ref/view_r2_c2.png")," >>"$csv"
done
# Cycles' light field: the 25 views at the lowest measured-curve-interpolated spp that reaches 35 dB on
# the centre view, rendered one after the other in one process (its data kept between them, as
# lf_scene.py renders a light field), scored on the five reference views like prolit's.
spp35=$(/usr/bin/python3 - "$csv" <<'PY'
import csv, math, sys
cyc = sorted((int(r["setting"].split()[0]), float(r["psnr_db"])) for r in csv.DictReader(open(sys.argv[1])))
for (s0, p0), (s1, p1) in zip(cyc, cyc[1:]):
    if p0 < 35.0 <= p1:
        print(math.ceil(math.exp(math.log(s0) + (35.0 - p0) / (p1 - p0) * (math.log(s1) - math.log(s0)))))
        break
else:
    print(max(s for s, _ in cyc))
PY
)
if [ ! -f "$out/cycles_lf$spp35.seconds" ]; then
  cycles "$spp35" 1 all "$out/cycles_lf$spp35" >"$out/cycles_lf$spp35.seconds"
fi
for v in $views; do
  echo "cycles,light field $spp35 spp,$(cat "$out/cycles_lf$spp35.seconds"),$v,$(psnr "$(cycles_png "$out/cycles_lf$spp35" "$v")" "$out/ref/$v.png")," >>"$csv"
done
# prolit: NAME then the render options.
configs=(
  "path 16 spp|--integrator path --spp 16"
  "path 24 spp|--integrator path --spp 24"
  "path 32 spp|--integrator path --spp 32"
  "path 48 spp|--integrator path --spp 48"
  "path 64 spp|--integrator path --spp 64"
  "path 96 spp|--integrator path --spp 96"
  "path 16 spp shared|--integrator path --spp 16 --view-sharing on"
  "path 32 spp shared|--integrator path --spp 32 --view-sharing on"
  "path 2 spp glass 16 shared|--integrator path --spp 2 --glass-spp 16 --view-sharing on"
  "path 4 spp glass 16 shared|--integrator path --spp 4 --glass-spp 16 --view-sharing on"
  "path 4 spp glass 32 shared|--integrator path --spp 4 --glass-spp 32 --view-sharing on"
  "path 8 spp glass 32 shared|--integrator path --spp 8 --glass-spp 32 --view-sharing on"
  "cache default (2 spp shared)|--quality default"
  "cache default 4 spp glass 16 shared|--quality default --spp 4 --glass-spp 16"
  "cache high (4 spp glass 32 shared)|--quality high"
  "cache default 2 spp unshared|--quality default --view-sharing off"
  "cache default 4 spp glass 16 unshared|--quality default --spp 4 --glass-spp 16 --view-sharing off"
  "cache default 8 spp unshared|--quality default --spp 8 --view-sharing off"
  "cache default 8 spp glass 16 unshared|--quality default --spp 8 --glass-spp 16 --view-sharing off"
)
for c in "${configs[@]}"; do
  name=${c%%|*} opts=${c#*|}
  # shellcheck disable=SC2086 # opts is a list of options
  best=$(faster_render_seconds "$out/prolit" "$out/prolit_scene.json" $opts --labels-all-views)
  for v in $views; do
    glass=$(bash tools/psnr_by_label.sh "$out/ref/$v.png" "$out/prolit/$v.png" "$out/prolit/labels/${v}_segmentation.png" | awk '{print $5}')
    echo "prolit,$name,$best,$v,$(psnr "$out/prolit/$v.png" "$out/ref/$v.png"),$glass" >>"$csv"
  done
done
column -s, -t "$csv"
/usr/bin/python3 - "$csv" "$scene" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
lf = [r for r in rows if r["renderer"] == "cycles" and r["setting"].startswith("light field")]
cycles_s = float(lf[0]["seconds_per_light_field"])
print(f"{sys.argv[2]}: Cycles' light field at {lf[0]['setting'].split()[2]} spp (the centre view's 35 dB, interpolated from the "
      f"single-view curve): {cycles_s:.1f} s for 25 views; lowest PSNR over the five views {min(float(r['psnr_db']) for r in lf):.2f} dB, "
      f"centre {float(lf[0]['psnr_db']):.2f} dB")
configs = {}
for r in rows:
    if r["renderer"] == "prolit":
        c = configs.setdefault(r["setting"], {"s": float(r["seconds_per_light_field"]), "all": [], "glass": []})
        c["all"].append(float(r["psnr_db"]))
        c["glass"].append(float(r["psnr_glass_db"]))
print(f"{'prolit configuration':30s} {'s/LF':>6s} {'min dB':>7s} {'centre':>7s} {'min glass':>9s} {'x Cycles time':>13s}")
for name, c in configs.items():
    ratio = f"{c['s'] / cycles_s:.2f}"
    print(f"{name:30s} {c['s']:6.2f} {min(c['all']):7.2f} {c['all'][0]:7.2f} {min(c['glass']):9.2f} {ratio:>13s}")
PY
