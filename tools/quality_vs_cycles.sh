#!/usr/bin/env bash
# PSNR against time per light field for prolit's --quality presets and for Blender Cycles, on the
# peer's scene (../shared/bench/blender/lf_scene.py), measured in the same run on this machine:
#   - reference: Cycles' centre view at 1,024 spp (the peer as it is: 8-bit sRGB textures);
#   - Cycles: the centre view at 2..128 spp; a light field is 25 such renders (Cycles renders views one
#     by one, with nothing shared), so its time per light field is 25 x the view's render time;
#   - prolit: each preset renders the whole light field (25 views, labels) twice; the faster run's own
#     time counts, and PSNR is that of its centre view.
# Writes OUT/quality_vs_cycles.csv and the plot OUT/quality_vs_cycles.png (docs/quality-vs-time.png
# is one), and prints the table docs/performance.md quotes. Outside the default suite (needs Blender).
#   bash tools/quality_vs_cycles.sh [OUT]
# Needs the Debian packages blender, python3-numpy, python3-matplotlib (installed when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-/tmp/prolit-quality-vs-cycles}
peer=../shared/bench/blender/lf_scene.py
[ -f "$peer" ] || { echo "quality_vs_cycles: the peer scene $peer is missing" >&2; exit 2; }
for p in blender python3-numpy python3-matplotlib; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$p"
done
[ -x build/tools/prolit ] || bash tools/setup.sh demo
mkdir -p "$out"
blend() { blender -b --factory-startup -noaudio --python-exit-code 1 --python "$peer" -- "$@"; }
timing() { grep '^TIMING ' | sed 's/^TIMING //' | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["render_views_only_s"])'; }
psnr() { oiiotool "$1" "$2" --diff 2>&1 | awk '/Peak SNR/{print $NF; exit}'; }
blend --views 0 --out "$out/export" >/dev/null
blend --views 1 --spp 1024 --seed 0 --no-export --out "$out/ref1024" >/dev/null
ref=$out/ref1024/view_r2_c2.png
cat >"$out/export/prolit_scene.json" <<'JSON'
{
  "prolit_scene": 1,
  "gltf": [{"file": "scene.glb", "light_units": "radiometric"}],
  "environment": {"color": [0.35, 0.40, 0.50]},
  "rig": {"rows": 5, "cols": 5, "baseline": 0.001, "width": 224, "height": 224, "hfov_deg": 40, "camera": "view_r2_c2"}
}
JSON
csv=$out/quality_vs_cycles.csv
echo "renderer,setting,seconds_per_light_field,psnr_db" >"$csv"
for spp in 2 4 8 16 32 64 128; do
  s=$(blend --views 1 --spp "$spp" --seed 1 --no-export --out "$out/cycles$spp" | timing)
  echo "cycles,$spp spp,$(/usr/bin/python3 -c "print(25 * $s)"),$(psnr "$out/cycles$spp/view_r2_c2.png" "$ref")" >>"$csv"
done
for q in draft default high; do
  best=
  for run in 1 2; do
    rm -rf "$out/prolit-$q"
    s=$(./build/tools/prolit render "$out/export/prolit_scene.json" --quality "$q" --out "$out/prolit-$q" | awk '/^rendered/{for (i = 1; i <= NF; ++i) if ($i == "in") print $(i + 1)}')
    best=$(/usr/bin/python3 -c "print(min(float(x) for x in '$best $s'.split()))")
  done
  echo "prolit,$q,$best,$(psnr "$out/prolit-$q/view_r2_c2.png" "$ref")" >>"$csv"
done
column -s, -t "$csv"
/usr/bin/python3 - "$csv" "$out/quality_vs_cycles.png" <<'PY'
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = list(csv.DictReader(open(sys.argv[1])))
fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
cyc = [r for r in rows if r["renderer"] == "cycles"]
ax.plot([float(r["seconds_per_light_field"]) for r in cyc], [float(r["psnr_db"]) for r in cyc], "o-", color="tab:gray",
        label="Blender Cycles 3.4 (25 x one view)")
for r in cyc:
    ax.annotate(r["setting"], (float(r["seconds_per_light_field"]), float(r["psnr_db"])), textcoords="offset points", xytext=(4, -10),
                fontsize=7, color="tab:gray")
for r in rows:
    if r["renderer"] == "prolit":
        ax.plot(float(r["seconds_per_light_field"]), float(r["psnr_db"]), "s", markersize=8, label="prolit --quality " + r["setting"])
ax.axhline(33, color="tab:red", lw=0.8, ls="--", label="issue 14 target, whole image (33 dB)")
ax.set_xscale("log")
ax.set_xlabel("seconds per light field (25 views of 224x224), 2 cores")
ax.set_ylabel("PSNR of the centre view vs Cycles 1,024 spp (dB)")
ax.set_title("lf_scene.py: quality against time", fontsize=10)
ax.grid(True, which="both", lw=0.3)
ax.legend(fontsize=7, loc="lower right")
fig.tight_layout()
fig.savefig(sys.argv[2])
PY
echo "plot: $out/quality_vs_cycles.png"
