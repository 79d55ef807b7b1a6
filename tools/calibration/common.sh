# Shared by the comparison scripts (tools/*_vs_cycles.sh, tools/calibrate_vs_cycles.sh,
# tools/scenario_fidelity.sh): sourced, not run. Defines:
#   cmp_out_dir ARG DEFAULT MARKER: prints the absolute output folder (ARG, or DEFAULT when ARG is
#     empty; a relative ARG is relative to the directory the user ran the script from, so call it
#     before the script changes directory). The folder is created when missing; an existing one is
#     used only when it is empty or was made by the same script (it holds MARKER), since the scripts
#     delete and rewrite their own subfolders in it: a folder holding anything else is refused, with
#     exit status 2, so no user file is ever deleted or overwritten.
#   json_of FILE KEY...: the value at that key path of a JSON file, as JSON.
#   psnr A B: PSNR in dB of two images of the same size (oiiotool --diff).
#   faster_render_seconds DIR ARGS...: runs `prolit render ARGS... --out DIR` twice (DIR deleted before
#     each: callers pass a folder inside their own marked output folder) and prints the faster run's
#     own "rendered ... in S s" time; DIR keeps the second run's output.
#   write_prolit_scene FILE GLB WORLD_RGB: the 5-line prolit scene wrapper of a Blender-exported glTF
#     (radiometric light units, the uniform world colour, the 5x5 rig of lf_scene.py centred on its
#     view_r2_c2 camera).
cmp_out_dir() {
  local dir=${1:-$2} marker=$3
  case "$dir" in /*) ;; *) dir=$PWD/$dir ;; esac
  if [ -e "$dir" ] && [ ! -d "$dir" ]; then
    echo "$dir: exists and is not a folder" >&2
    return 2
  fi
  if [ -d "$dir" ] && [ -n "$(ls -A "$dir")" ] && [ ! -f "$dir/$marker" ]; then
    echo "$dir: not empty and not an earlier output of this script (no $marker in it); name a new or empty folder" >&2
    return 2
  fi
  mkdir -p "$dir" && touch "$dir/$marker" && (cd "$dir" && pwd -P)
}
json_of() { /usr/bin/python3 -c 'import functools,json,sys; print(json.dumps(functools.reduce(lambda v, k: v[k], sys.argv[2:], json.load(open(sys.argv[1])))))' "$@"; }
psnr() { oiiotool "$1" "$2" --diff 2>&1 | awk '/Peak SNR/{print $NF; exit}'; }
faster_render_seconds() {
  local dir=$1 best='' s _
  shift
  for _ in 1 2; do
    rm -rf "$dir"
    s=$(./build/tools/prolit render "$@" --out "$dir" | awk '/^rendered/{for (i = 1; i <= NF; ++i) if ($i == "in") print $(i + 1)}')
    best=$(/usr/bin/python3 -c "print(min(float(x) for x in '$best $s'.split()))")
  done
  echo "$best"
}
write_prolit_scene() {
  cat >"$1" <<JSON
{
  "prolit_scene": 1,
  "gltf": [{"file": "$2", "light_units": "radiometric"}],
  "environment": {"color": $3},
  "rig": {"rows": 5, "cols": 5, "baseline": 0.001, "width": 224, "height": 224, "hfov_deg": 40, "camera": "view_r2_c2"}
}
JSON
}
