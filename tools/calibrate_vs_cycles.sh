#!/usr/bin/env bash
# Calibration of prolit's path integrator against Blender Cycles, one effect at a time, on the peer's
# scene (../shared/bench/blender/lf_scene.py): a point light on a Lambertian plane, the uniform world
# alone, one texture, one diffuse bounce, the whole scene, and the glass alone in the world (a furnace:
# exact answer the world colour). For each case Blender builds the scene,
# strips it down (tools/calibration/cycles_case.py), exports it as glTF and renders the centre view
# with Cycles; prolit renders the same glTF with the path integrator at the same spp and diffuse-bounce
# limit; tools/calibration/compare_regions.py prints the mean linear radiance per region (floor, wall,
# cup) of both, prolit's excess in percent and, for the plain cases, the analytic value.
# Outside the default test suite (it needs Blender and takes minutes); docs/performance.md quotes it.
#   bash tools/calibrate_vs_cycles.sh [OUT] [SPP] [CASE...]
# GLASS_BOUNCES=N (environment) lifts both renderers' limits on glass paths: Cycles' glossy and
# transmission bounces become N (lf_scene.py's defaults are 8 and 16), prolit's --max-depth becomes
# 2N + the case's diffuse bounces (its default is 16 events of any kind). The glass_world case shows
# why this matters: the cup's solid stem and foot hold long total-internal-reflection chains.
# Needs the Debian packages blender, python3-numpy and python3-openimageio (installed when missing).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tools/calibration/common.sh
. "$here/calibration/common.sh"
out=$(cmp_out_dir "${1:-}" /tmp/prolit-calibration .calibrate_vs_cycles) || exit 2
cd "$here/.."
spp=${2:-1024}
shift $(($# < 2 ? $# : 2))
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(point_plane world_plane texture_plane one_bounce full_scene glass_world)
peer=../shared/bench/blender/lf_scene.py
[ -f "$peer" ] || { echo "calibrate_vs_cycles: the peer scene $peer is missing" >&2; exit 2; }
case "$spp" in '' | *[!0-9]*) echo "calibrate_vs_cycles: SPP must be a positive integer, not '$spp'" >&2; exit 2 ;; esac
glass=${GLASS_BOUNCES:-}
case "$glass" in *[!0-9]*) echo "calibrate_vs_cycles: GLASS_BOUNCES must be a positive integer, not '$glass'" >&2; exit 2 ;; esac
peer_limits=()
[ -z "$glass" ] || peer_limits=(--glossy-bounces "$glass" --transmission-bounces "$glass")
for p in blender python3-numpy python3-openimageio; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$p"
done
[ -x build/tools/prolit ] || bash tools/setup.sh demo
mkdir -p "$out"
bounces_of() { /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["diffuse_bounces"])' "$1"; }
world_of() { /usr/bin/python3 -c 'import json,sys; print(json.dumps(json.load(open(sys.argv[1]))["world_rgb"]))' "$1"; }
for c in "${cases[@]}"; do
  echo "== $c"
  CAL_CASE=$c CAL_OUT="$out" CAL_SPP=$spp blender -b --factory-startup -noaudio --python-exit-code 1 \
    --python "$peer" --python tools/calibration/cycles_case.py -- --views 0 --no-export --out "$out/peer" "${peer_limits[@]}" >"$out/$c.blender.log" 2>&1 ||
    { tail -20 "$out/$c.blender.log" >&2; exit 1; }
  cat >"$out/$c.prolit.json" <<JSON
{
  "prolit_scene": 1,
  "description": "calibration case $c of tools/calibrate_vs_cycles.sh (glTF exported by Blender)",
  "gltf": [{"file": "$c.glb", "light_units": "radiometric"}],
  "environment": {"color": $(world_of "$out/$c.json")},
  "rig": {"rows": 1, "cols": 1, "baseline": 0.001, "width": 224, "height": 224, "hfov_deg": 40, "camera": "view_r2_c2"}
}
JSON
  rm -rf "$out/$c.prolit"
  bounces=$(bounces_of "$out/$c.json")
  depth=()
  [ -z "$glass" ] || depth=(--max-depth $((2 * glass + bounces)))
  ./build/tools/prolit render "$out/$c.prolit.json" --integrator path --spp "$spp" --texture-filter point \
    --max-diffuse-bounces "$bounces" "${depth[@]}" --exr --no-labels --out "$out/$c.prolit" >"$out/$c.prolit.log" 2>&1 ||
    { tail -20 "$out/$c.prolit.log" >&2; exit 1; }
  /usr/bin/python3 tools/calibration/compare_regions.py "$out" "$c" "$out/$c.prolit/view_r0_c0.exr" | tee "$out/$c.result.txt"
done
