#!/usr/bin/env bash
# End-to-end checks of the prolit CLI: outputs of a render, and bad input giving a clear error,
# a non-zero exit and no output folder. Usage: test_cli.sh PROLIT_BINARY SOURCE_DIR
set -uo pipefail
prolit=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
check() {  # check <description> <condition...>
  local what=$1
  shift
  if "$@"; then echo "ok   - $what"; else echo "FAIL - $what"; fails=$((fails + 1)); fi
}
expect_error() {  # expect_error <description> <pattern> <args...>: non-zero exit, message matches, no output
  local what=$1 pattern=$2
  shift 2
  local out="$tmp/out_$RANDOM"
  "$prolit" "$@" --out "$out" >"$tmp/stdout" 2>"$tmp/stderr"
  local rc=$?
  check "$what: non-zero exit" test $rc -ne 0
  check "$what: message matches '$pattern'" grep -qE -- "$pattern" "$tmp/stderr"
  check "$what: no output folder" test ! -e "$out"
  check "$what: no partial folder" bash -c "! ls -a '$tmp' | grep -q partial"
}

# --- a real render of a small scene
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/frame" --width 48 --height 40 --spp 1 >"$tmp/log" 2>&1
rc=$?
check "render exits 0" test $rc -eq 0 || cat "$tmp/log"
check "25 views written" test "$(ls "$tmp/frame"/view_r*_c*.png | wc -l)" -eq 25
check "labels written" test -f "$tmp/frame/labels/view_r2_c2_segmentation.png" -a -f "$tmp/frame/labels/view_r2_c2_depth.exr"
check "frame.json has 25 views" test "$(grep -c '"name": "view_r' "$tmp/frame/frame.json")" -eq 25
check "frame.json names the cup's class" grep -q '"class": "wine_cup"' "$tmp/frame/frame.json"
check "view size follows --width/--height" bash -c "oiiotool --info '$tmp/frame/view_r0_c0.png' | grep -qE '48 x +40'"
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/again" --width 48 --height 40 --spp 1 --exr --threads 1 >/dev/null 2>&1
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/frame_exr" --width 48 --height 40 --spp 1 --exr --threads 2 >/dev/null 2>&1
check "same scene and seed give identical files on 1 and 2 threads (EXR included)" diff -r "$tmp/again" "$tmp/frame_exr"
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/frame" --width 8 --height 8 --spp 1 >"$tmp/log2" 2>&1
check "existing output folder is refused" test $? -ne 0
check "existing output folder is kept" test -f "$tmp/frame/view_r0_c0.png"
check "--help explains options" bash -c "'$prolit' render --help | grep -q -- '--boundary-width'"
"$prolit" render "$src/scenes/demo/wine_cup.json" --width 32 --height 32 --spp 4 --debug-pixel 12 16 16 3 >"$tmp/dbg" 2>&1
check "--debug-pixel prints one sample's radiance" grep -qE "view 12 pixel \(16, 16\) sample 3: radiance [0-9.e+-]+ [0-9.e+-]+ [0-9.e+-]+" "$tmp/dbg"

# --- bad input
expect_error "missing scene" "not exist|not found" render "$tmp/nope.json"
printf '{\n  "prolit_scene": 1,\n  "objects": [ oops ]\n}\n' >"$tmp/malformed.json"
expect_error "malformed JSON" "malformed.json.*line 3" render "$tmp/malformed.json"
printf '{"prolit_scene": 1, "objects": [], "colour": 1}\n' >"$tmp/unknown.json"
expect_error "unknown key" "unknown.json.*unknown key 'colour'" render "$tmp/unknown.json"
printf '{"prolit_scene": 1, "materials": {"g": {"type": "dielectric"}}, "objects": [{"mesh": "missing.ply", "material": "g"}]}\n' >"$tmp/nomesh.json"
expect_error "missing mesh file" "missing.ply.*not found" render "$tmp/nomesh.json"
printf '{"prolit_scene": 1, "materials": {"g": {"type": "dielectric", "ior": 0.5}}, "objects": [{"shape": {"type": "box", "size": [1,1,1]}, "material": "g"}], "rig": {"look_at": {"eye": [0,0,2], "target": [0,0,0]}}}\n' >"$tmp/badior.json"
expect_error "impossible IOR" "badior.json.*ior" render "$tmp/badior.json"
printf '{"prolit_scene": 1, "materials": {"g": {"type": "diffuse"}}, "objects": [{"shape": {"type": "box", "size": [1,1,1]}, "material": "g"}], "rig": {"rows": 0}}\n' >"$tmp/badrig.json"
expect_error "impossible rig" "badrig.json.*rows" render "$tmp/badrig.json"
if [ -d /usr/share/assimp/models/glTF2 ]; then
  expect_error "glTF with indices out of range" "IndexOutOfRange.gltf.*(range|index)" render /usr/share/assimp/models/glTF2/IndexOutOfRange/IndexOutOfRange.gltf
  expect_error "glTF with missing buffer" "BoxTextured.gltf" render /usr/share/assimp/models/glTF2/MissingBin/BoxTextured.gltf
  expect_error "glTF with Inf vertices" "BoxWithInfinites.glb.*(NaN|Inf|finite)" render /usr/share/assimp/models/glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb
fi
# An open dielectric mesh renders, with a warning that counts the open edges.
printf '{"prolit_scene": 1, "materials": {"g": {"type": "dielectric"}}, "objects": [{"shape": {"type": "quad", "size": [1,1]}, "material": "g"}], "rig": {"look_at": {"eye": [0,2,0.1], "target": [0,0,0]}, "width": 8, "height": 8}}\n' >"$tmp/open.json"
"$prolit" render "$tmp/open.json" --out "$tmp/open" --spp 1 >"$tmp/stdout" 2>"$tmp/stderr"
check "open dielectric mesh renders" test $? -eq 0
check "open dielectric mesh warns with the edge count" grep -qE "not closed \(4 open edges\)" "$tmp/stderr"

# --- scenario samples: one (scenario, seed, frame) gives identical bytes on 1 and 2 threads ---
scn="$src/tests/generator/data/small.json"
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --threads 1 --out "$tmp/s1" >/dev/null
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --threads 2 --out "$tmp/s2" >/dev/null
check "scenario render writes frame.json with the sample record" grep -q '"scenario_hash"' "$tmp/s1/frame.json"
(cd "$tmp/s1" && find . -type f | sort) > "$tmp/s1.list"
(cd "$tmp/s2" && find . -type f | sort) > "$tmp/s2.list"
check "scenario renders write the same files on 1 and 2 threads" cmp -s "$tmp/s1.list" "$tmp/s2.list"
same=1
while read -r f; do cmp -s "$tmp/s1/$f" "$tmp/s2/$f" || { echo "differs: $f"; same=0; }; done < "$tmp/s1.list"
check "scenario renders are byte-identical on 1 and 2 threads" test "$same" = 1
"$prolit" render --scenario "$scn" --seed 3 --contact-sheet 4 --sheet-columns 2 --out "$tmp/sheet.png" >/dev/null
check "contact sheet is a PNG" oiiotool --info "$tmp/sheet.png"
# --- options given with --scenario apply (and are recorded) or are refused; never ignored ---
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --spp 3 --max-depth 9 --out "$tmp/s3" >/dev/null
check "--spp and --max-depth apply to a scenario sample and are recorded" python3 -c "
import json, sys
j = json.load(open('$tmp/s3/frame.json'))
sys.exit(not (j['render']['spp'] == 3 and j['render']['max_depth'] == 9 and j['sample']['render_overrides'] == ['spp', 'max_depth']))"
check "an override changes the pixels" bash -c "! cmp -s '$tmp/s1/view_r0_c0.png' '$tmp/s3/view_r0_c0.png'"
check "no override, no render_overrides record" bash -c "! grep -q render_overrides '$tmp/s1/frame.json'"
expect_error "--width with --scenario" "--width does not apply to --scenario" render --scenario "$scn" --width 64
expect_error "--look-at with --scenario" "--look-at does not apply to --scenario" render --scenario "$scn" --look-at 0 0 1 0 0 0
expect_error "--frame without --scenario" "--frame needs --scenario" render "$src/scenes/demo/wine_cup.json" --frame 2
expect_error "--exr with a contact sheet" "--exr does not apply to a contact sheet" render --scenario "$scn" --contact-sheet 2 --exr
expect_error "--png-level with a contact sheet" "--png-level does not apply to a contact sheet" render --scenario "$scn" --contact-sheet 2 --png-level 1
expect_error "--png-level with --debug-pixel" "--png-level does not apply to --debug-pixel" render "$src/scenes/demo/wine_cup.json" --debug-pixel 12 16 16 3 --png-level 1
expect_error "transparent shadows with the path integrator" "count it twice" render "$src/scenes/demo/wine_cup.json" --integrator path --transparent-shadows
expect_error "transparent shadows with the path integrator (scenario override)" "count it twice" render --scenario "$scn" --integrator path --transparent-shadows
expect_error "cache options without the cache" "--cache-spacing needs --indirect cache" render "$src/scenes/demo/wine_cup.json" --indirect none --cache-spacing 8
expect_error "--split-depth with the path integrator (it has no splits)" "--split-depth applies to the specular integrator" render "$src/scenes/demo/wine_cup.json" --integrator path --split-depth 4
expect_error "--split-depth with --integrator path over a preset" "--split-depth applies to the specular integrator" render "$src/scenes/demo/wine_cup.json" --quality high --integrator path --split-depth 3
expect_error "--max-diffuse-bounces with the specular integrator without the cache" "max_diffuse_bounces \(--max-diffuse-bounces\) applies to the path integrator" render "$src/scenes/demo/wine_cup.json" --indirect none --max-diffuse-bounces 2
expect_error "--max-diffuse-bounces over a scenario whose cache --indirect none turns off" "max_diffuse_bounces \(--max-diffuse-bounces\) applies" render --scenario "$scn" --indirect none --max-diffuse-bounces 2
python3 -c "
import json
j = json.load(open('$scn'))
j['render'] = {'integrator': 'path', 'spp': 1}
json.dump(j, open('$tmp/path_scenario.json', 'w'))"
expect_error "--split-depth over a scenario of the path integrator" "split_depth \(--split-depth\) applies to the specular integrator" render --scenario "$tmp/path_scenario.json" --split-depth 3
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/mdb0" --width 32 --height 24 --spp 1 --indirect cache --cache-samples 16 --max-diffuse-bounces 0 >/dev/null 2>&1
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/mdb9" --width 32 --height 24 --spp 1 --indirect cache --cache-samples 16 >/dev/null 2>&1
check "--max-diffuse-bounces applies to the cache's paths (0 bounces: different pixels)" bash -c "test -f '$tmp/mdb0/view_r2_c2.png' -a -f '$tmp/mdb9/view_r2_c2.png' && ! cmp -s '$tmp/mdb0/view_r2_c2.png' '$tmp/mdb9/view_r2_c2.png'"
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/qpath" --width 16 --height 16 --quality default --integrator path --spp 1 >"$tmp/qpath.log" 2>&1
check "--quality default --integrator path renders (the preset's split depth and cache give way, not refused)" bash -c "test -f '$tmp/qpath/view_r2_c2.png' && grep -q '\"integrator\": \"path\"' '$tmp/qpath/frame.json'"
expect_error "an unknown quality preset" "--quality" render "$src/scenes/demo/wine_cup.json" --quality ultra
expect_error "cache options with the draft preset (no cache)" "--cache-samples needs --indirect cache" render "$src/scenes/demo/wine_cup.json" --quality draft --cache-samples 8
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --quality draft --spp 2 --centre-view-only --out "$tmp/s5" >/dev/null
check "--quality applies over a scenario, options given with it win, and both are recorded" python3 -c "
import json, sys
j = json.load(open('$tmp/s5/frame.json'))
r = j['render']
sys.exit(not (r['spp'] == 2 and r['indirect'] == 'none' and r['split_depth'] == 1 and 'quality' in j['sample']['render_overrides']))"
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --glass-spp 6 --centre-view-only --out "$tmp/s6" >/dev/null
check "--glass-spp applies over a scenario, is recorded, and the glass pixels got their samples" python3 -c "
import json, sys
j = json.load(open('$tmp/s6/frame.json'))
r = j['render']
pixels = j['rig']['width'] * j['rig']['height']
sys.exit(not (r['glass_spp'] == 6 and j['sample']['render_overrides'] == ['glass_spp']
              and r['spp'] * pixels < r['stats']['camera_samples'] < 6 * pixels))"
expect_error "a negative --glass-spp" "--glass-spp" render "$src/scenes/demo/wine_cup.json" --glass-spp -1
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --glass-spp 4 --glass-max-spp 32 --glass-noise 0.02 --centre-view-only --out "$tmp/s7" >/dev/null
check "--glass-max-spp and --glass-noise apply over a scenario and are recorded; glass pixels got 4 to 32 samples" python3 -c "
import json, sys
j = json.load(open('$tmp/s7/frame.json'))
r = j['render']; st = r['stats']
sys.exit(not (r['glass_max_spp'] == 32 and abs(r['glass_noise'] - 0.02) < 1e-6
              and j['sample']['render_overrides'] == ['glass_spp', 'glass_max_spp', 'glass_noise']
              and 4 * st['glass_pixels'] < st['glass_samples'] < 32 * st['glass_pixels']))"
expect_error "--glass-noise nan" "glass-noise: not a finite" render "$src/scenes/demo/wine_cup.json" --glass-max-spp 8 --glass-noise nan
expect_error "--glass-noise 0" "--glass-noise" render "$src/scenes/demo/wine_cup.json" --glass-noise 0
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --view-sharing on --out "$tmp/vs_on" >/dev/null
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --view-sharing off --out "$tmp/vs_off" >/dev/null
check "--view-sharing applies over a scenario and is recorded; on, most pixels take other views' samples" python3 -c "
import json, sys
on, off = (json.load(open('$tmp/vs_' + k + '/frame.json')) for k in ('on', 'off'))
pixels = len(on['views']) * on['rig']['width'] * on['rig']['height']
sys.exit(not (on['render']['view_sharing'] is True and 0.5 * pixels < on['render']['stats']['shared_pixels'] < pixels
              and 'view_sharing' not in off['render'] and off['sample']['render_overrides'] == ['view_sharing']))"
check "view sharing changes the views' pixels, not the labels" bash -c "! cmp -s '$tmp/vs_on/view_r0_c0.png' '$tmp/vs_off/view_r0_c0.png' && cmp -s '$tmp/vs_on/labels/view_r2_c2_segmentation.png' '$tmp/vs_off/labels/view_r2_c2_segmentation.png'"
expect_error "a --view-sharing that is neither on nor off" "--view-sharing" render "$src/scenes/demo/wine_cup.json" --view-sharing yes
expect_error "the irradiance cache with the path integrator" "irradiance cache is for the specular integrator" render "$src/scenes/demo/wine_cup.json" --integrator path --indirect cache
"$prolit" render --scenario "$scn" --seed 3 --frame 1 --indirect cache --cache-samples 16 --centre-view-only --out "$tmp/s4" >/dev/null
check "--indirect cache renders the centre view alone and records the cache" python3 -c "
import json, sys
j = json.load(open('$tmp/s4/frame.json'))
r = j['render']
sys.exit(not (j['rig']['rows'] == 1 and r['indirect'] == 'cache' and r['cache_samples'] == 16 and r['stats']['cache_records'] > 0))"
if "$prolit" bench --generate 1 --spp 4 >"$tmp/log" 2>&1; then rc=0; else rc=$?; fi
check "bench --generate refuses --spp (it times generate as it runs)" bash -c "test $rc -ne 0 && grep -q -- '--spp does not apply to --generate' '$tmp/log'"
if "$prolit" bench --frames 1 --png-level 1 >"$tmp/log" 2>&1; then rc=0; else rc=$?; fi
check "bench refuses --png-level without --generate (nothing else writes files)" bash -c "test $rc -ne 0 && grep -q -- '--png-level needs --generate' '$tmp/log'"
# bench --sequences: physics per sequence. A falling-only scenario drops in every sequence; a
# flying-only one never simulates (0 drops, 0 steps, 0 s).
for mode in falling flying; do
  python3 -c "
import json
s = json.load(open('$src/scenes/scenarios/prolit.json'))
s['motion']['modes'] = {'flying': 1 if '$mode' == 'flying' else 0, 'falling': 1 if '$mode' == 'falling' else 0}
json.dump(s, open('$tmp/$mode.json', 'w'))"
  "$prolit" bench --scenario "$tmp/$mode.json" --sequences 3 >"$tmp/bench_$mode.log" 2>&1
  check "bench --sequences runs ($mode)" test $? -eq 0
done
check "bench --sequences: every falling sequence drops, and the table has median/p95/max and the slowest" bash -c "
grep -q '3 sequences (3 with drops)' '$tmp/bench_falling.log' && grep -qE '^per sequence +mean +median +p95 +max' '$tmp/bench_falling.log' &&
grep -qE '^physics s ' '$tmp/bench_falling.log' && grep -qE '^  sequence +[0-2]: .* drops, [1-9][0-9]* steps' '$tmp/bench_falling.log'"
check "bench --sequences: a flying scenario simulates nothing" bash -c "
grep -q '3 sequences (0 with drops)' '$tmp/bench_flying.log' && grep -qE '^steps +0 +0 +0 +0$' '$tmp/bench_flying.log' &&
grep -qE '^physics s +0.000 +0.000 +0.000 +0.000$' '$tmp/bench_flying.log'"
if "$prolit" bench --sequences 3 >"$tmp/log" 2>&1; then rc=0; else rc=$?; fi
check "bench --sequences refuses to run without --scenario" bash -c "test $rc -ne 0 && grep -q -- '--sequences: needs --scenario' '$tmp/log'"
if "$prolit" bench --scenario "$tmp/falling.json" --sequences 3 --spp 4 >"$tmp/log" 2>&1; then rc=0; else rc=$?; fi
check "bench --sequences refuses a render option (it renders nothing)" bash -c "test $rc -ne 0 && grep -q -- '--spp does not apply to --sequences' '$tmp/log'"
if "$prolit" bench --scenario "$tmp/falling.json" --sequences 3 --threads 2 >"$tmp/log" 2>&1; then rc=0; else rc=$?; fi
check "bench --sequences refuses --threads (one thread samples them)" bash -c "test $rc -ne 0 && grep -q -- '--threads does not apply to --sequences' '$tmp/log'"
printf '{"prolit_scenario": 1, "objects": {"classes": ["wine_cup"]}, "environments": ["room"], "camera": {"distance_m": [0.6, 0.3]}}' > "$tmp/bad_scenario.json"
if "$prolit" render --scenario "$tmp/bad_scenario.json" --out "$tmp/bad_out" 2>"$tmp/scn_err"; then rc=0; else rc=$?; fi
check "invalid scenario exits 1" test "$rc" = 1
check "invalid scenario error names the file and key" grep -q "bad_scenario.json at /camera/distance_m: empty range" "$tmp/scn_err"
check "invalid scenario writes nothing" test ! -e "$tmp/bad_out"

echo "$fails failure(s)"
# --- one default: a scene rendered without options is rendered as --quality default renders it ---
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/plain" --width 32 --height 24 >/dev/null 2>&1
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/preset" --width 32 --height 24 --quality default >/dev/null 2>&1
check "render without options uses the default preset (cache, view sharing) and gives its bytes" bash -c "python3 -c \"
import json,sys
r=json.load(open('$tmp/plain/frame.json'))['render']
sys.exit(0 if r['indirect']=='cache' and r['view_sharing'] and r['spp']==2 else 1)\" && for v in '$tmp'/plain/view_*.png; do cmp -s \"\$v\" '$tmp'/preset/\$(basename \"\$v\") || exit 1; done"
"$prolit" render "$src/scenes/demo/wine_cup.json" --out "$tmp/pathalone" --width 16 --height 12 --integrator path --spp 1 >/dev/null 2>&1
check "--integrator path alone drops the default's cache" python3 -c "
import json,sys
sys.exit(0 if json.load(open('$tmp/pathalone/frame.json'))['render']['indirect']=='none' else 1)"

exit $((fails > 0))
