#!/usr/bin/env bash
# Compares prolit's path integrator with Blender Cycles on the same glTF light-field scene
# (../shared/bench/blender/lf_scene.py builds it). Needs the Debian packages blender and
# python3-numpy (installed here when missing). Writes everything under OUT (default
# /tmp/prolit-vs-cycles) and prints the time/PSNR tables that docs/performance.md quotes.
#   bash tools/bench_vs_cycles.sh [OUT] [LF_SCENE_PY]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tools/calibration/common.sh
. "$here/calibration/common.sh"
out=$(cmp_out_dir "${1:-}" /tmp/prolit-vs-cycles .bench_vs_cycles) || exit 2
cd "$here/.."
script=${2:-../shared/bench/blender/lf_scene.py}
[ -f "$script" ] || { echo "lf_scene.py not found at $script" >&2; exit 2; }
for p in blender python3-numpy; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$p"
done
[ -x build/tools/prolit ] || bash tools/setup.sh demo
blend() { blender -b --factory-startup -noaudio --python-exit-code 1 --python "$script" -- "$@"; }
mkdir -p "$out"
blend --views 0 --out "$out/export" | grep TIMING || true
blend --views 1 --spp 1024 --seed 0 --no-export --out "$out/ref1024" | grep TIMING
echo "Cycles, centre view only (render time in the TIMING json):"
for spp in 8 16 32 64; do
  blend --views 1 --spp "$spp" --seed 1 --no-export --out "$out/cycles$spp" | grep TIMING
  echo "spp $spp PSNR: $(oiiotool "$out/cycles$spp/view_r2_c2.png" "$out/ref1024/view_r2_c2.png" --diff 2>&1 | grep 'Peak SNR')"
done
cat >"$out/export/prolit_scene.json" <<'JSON'
{
  "prolit_scene": 1,
  "gltf": [{"file": "scene.glb", "light_units": "radiometric"}],
  "environment": {"color": [0.35, 0.40, 0.50]},
  "rig": {"rows": 5, "cols": 5, "baseline": 0.001, "width": 224, "height": 224, "hfov_deg": 40, "camera": "view_r2_c2"}
}
JSON
echo "prolit path integrator, centre view only:"
./build/tools/prolit bench "$out/export/prolit_scene.json" --integrator path --psnr-ref "$out/ref1024/view_r2_c2.png" \
  --psnr-spp 8 16 24 32 48 64 128 1024
