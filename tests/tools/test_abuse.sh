#!/usr/bin/env bash
# Hostile input (issue: reliability and security): names that leave the dataset folder, files that
# are not meshes or not regular files, --overwrite aimed at the input, its parent, the working
# directory or a folder prolit did not write, and rig numbers that would reach Embree. For each: a
# non-zero exit, a message naming the file or option, nothing written outside --out, nothing lost.
set -u
source "$(dirname "$0")/check_lib.sh"
# refused <log> <text> <command...>: exit != 0 and the message contains <text>
refused() {
  local log=$1 text=$2
  shift 2
  if "$@" >"$log" 2>&1; then return 1; fi
  grep -qF -- "$text" "$log"
}
cd "$tmp"
mkdir work && cd work
cp "$src/tests/generator/data/tiny.json" base.json
"$prolit" assets --out assets --segments 16 --points 10 >/dev/null 2>&1
mesh="$tmp/work/assets/tall_cup.ply"
user_scenario() {  # user_scenario <class name json> <mesh path>
  python3 - "$1" "$2" <<'PY'
import json, sys
s = json.load(open("base.json"))
s["objects"]["classes"] = [{"name": json.loads(sys.argv[1]), "mesh": sys.argv[2], "class_id": 9}]
json.dump(s, open("user.json", "w"))
PY
}

# 1. class names that would leave DIR/models
for name in '"../../../escaped"' '"/tmp/abs_escape"' '"a\u0000b"' '".hidden"' '"a/b"' '""'; do
  user_scenario "$name" "$mesh"
  check "class name $name is refused, naming the key" refused log "/objects/classes/0/name" "$prolit" generate --scenario user.json --frames 1 --seed 1 --out "ds_name"
  check "class name $name: no dataset folder and nothing outside" bash -c "test ! -e ds_name && test ! -e ../escaped && test ! -e /tmp/abs_escape.ply && test ! -e ../../escaped.ply"
done

# 2. a mesh that is not a mesh is never copied
echo "root:x:0:0:secret" >secret.ply
user_scenario '"cup"' "$tmp/work/secret.ply"
check "a non-mesh 'mesh' is refused" refused log "secret.ply" "$prolit" generate --scenario user.json --frames 1 --seed 1 --out ds_secret
check "and no copy of it lands in the dataset" bash -c "! grep -rqs secret ds_secret"
mkfifo fifo.ply
user_scenario '"cup"' "$tmp/work/fifo.ply"
check "a FIFO mesh is refused at once (no hang)" refused log "not a regular file" timeout 20 "$prolit" generate --scenario user.json --frames 1 --seed 1 --out ds_fifo
ln -s /dev/zero zero.ply
user_scenario '"cup"' "$tmp/work/zero.ply"
check "a mesh linked to /dev/zero is refused at once" refused log "not a regular file" timeout 20 "$prolit" generate --scenario user.json --frames 1 --seed 1 --out ds_zero
check "a scenario that is a FIFO is refused at once" refused log "not a regular file" timeout 20 "$prolit" generate --scenario fifo.ply --frames 1 --seed 1 --out ds_fifo2
printf '{"prolit_scenario": 1, "rig": {"width": 48, "height": 48, "hfov_deg": 10}, "objects": {"classes": ["wine_cup"]}, "environments": ["room"], "camera": {"distance_m": [0.3, 0.35]}}' >never.json
check "a scenario no seed could frame is refused before anything is written" refused log "can never frame its objects" timeout 60 "$prolit" generate --scenario never.json --frames 2 --seed 1 --out ds_never
check "...and leaves no output folder" test ! -e ds_never

# 3. --overwrite never removes what prolit did not write
"$prolit" generate --scenario base.json --frames 2 --seed 1 --out ds >/dev/null 2>&1
check "test dataset generated" test -f ds/manifest.json
echo keep >keep.txt
check "export --out the dataset's parent is refused" refused log "refusing" "$prolit" export ds --format coco --out . --overwrite
check "export --out .. is refused" refused log "refusing" "$prolit" export ds --format coco --out .. --overwrite
check "export --out / is refused" refused log "root" "$prolit" export ds --format coco --out / --overwrite
check "export --out the dataset itself is refused" refused log "input" "$prolit" export ds --format coco --out ds --overwrite
check "export --out inside the dataset is refused" refused log "input" "$prolit" export ds --format coco --out ds/coco
mkdir foreign && echo mine >foreign/notes.txt
check "export --overwrite of a folder prolit did not write is refused" refused log "is not output of \`prolit export\`" "$prolit" export ds --format coco --out foreign --overwrite
check "the dataset, its neighbours and the foreign folder are intact" bash -c "test -f ds/manifest.json && test -f keep.txt && test -f foreign/notes.txt"
check "export writes a marked folder" bash -c "'$prolit' export ds --format coco --out coco >/dev/null 2>&1 && test -f coco/prolit-export.json"
check "export --overwrite replaces its own earlier export" bash -c "'$prolit' export ds --format coco --out coco --overwrite >/dev/null 2>&1 && test -f coco/prolit-export.json"
# Authorship is proved by the manifest's content, and --overwrite replaces only what the command wrote.
rend() { "$prolit" render "$src/scenes/demo/wine_cup.json" --width 8 --height 8 --spp 1 "$@"; }
export -f rend
export prolit src
mkdir decoy && echo canary >decoy/canary.txt && echo '{"not": "prolit"}' >decoy/frame.json && echo '{"not": "prolit"}' >decoy/prolit-output.json
check "render --overwrite of a folder whose frame.json and manifest are not prolit's is refused" refused log "not a prolit output manifest" rend --out decoy --overwrite
check "...and the decoy's canary survives" bash -c "test -f decoy/canary.txt && grep -q canary decoy/canary.txt"
rend --out mine >/dev/null 2>&1
check "render writes its output manifest listing every file it wrote" python3 -c "
import json, os, sys
m = json.load(open('mine/prolit-output.json'))
files = sorted(os.path.relpath(os.path.join(d, f), 'mine') for d, _, fs in os.walk('mine') for f in fs if f != 'prolit-output.json')
sys.exit(0 if m['format'] == 'prolit-output' and m['command'] == 'render' and m['files'] == files and len(files) > 25 else 1)"
check "render --overwrite replaces its own output" bash -c "rend --out mine --overwrite >/dev/null 2>&1 && test -f mine/frame.json"
echo canary >mine/canary.txt
check "render --overwrite of its own output with a user's file added is refused, naming the file" refused log "canary.txt, which prolit did not write" rend --out mine --overwrite
check "...and the user's file survives" test -f mine/canary.txt
rm mine/canary.txt && ln -s ../keep.txt mine/link.txt
check "render --overwrite of its own output holding a link is refused" refused log "link.txt, which prolit did not write" rend --out mine --overwrite
rm mine/link.txt
check "export --overwrite of a render folder is refused (another command's output)" refused log "it was written by \`prolit render\`" "$prolit" export ds --format coco --out mine --overwrite
check "render --out . --overwrite is refused" refused log "working directory" "$prolit" render "$src/scenes/demo/wine_cup.json" --width 8 --height 8 --out . --overwrite
check "render --overwrite of a non-frame folder is refused" refused log "is not output of \`prolit render\`" "$prolit" render "$src/scenes/demo/wine_cup.json" --width 8 --height 8 --out foreign --overwrite
check "export --no-validate of a frame.json whose view name climbs out writes nothing outside --out" bash -c "rm -rf ds_climb ndds_climb && cp -r ds ds_climb && python3 -c \"
import json; p='ds_climb/frames/000000/frame.json'; j=json.load(open(p)); j['views'][12]['name']='../../../climbed'; json.dump(j, open(p, 'w'))\" && '$prolit' export ds_climb --format ndds --out ndds_climb --no-validate >/dev/null 2>&1; test ! -e ../climbed && test ! -e ../../climbed && test ! -e climbed && test ! -e climbed.png && test -f ndds_climb/rig000/view_r2_c2/000000.json"
check "export of a tampered dataset is refused (validates first)" bash -c "cp -r ds ds_bad && rm ds_bad/frames/000001/labels/view_r2_c2_instance.png && ! '$prolit' export ds_bad --format coco --out coco_bad >log 2>&1 && grep -q 'not a valid dataset' log && test ! -e coco_bad"

# 4. extreme rig numbers stop with the option's name, not SIGABRT in Embree
for args in "--focus-distance 1e-300" "--baseline 1e300" "--target 1e308 0 0 --distance 1 --azimuth 0 --elevation 0"; do
  # shellcheck disable=SC2086
  "$prolit" render "$src/scenes/demo/wine_cup.json" --width 8 --height 8 $args --out "r_extreme" >log 2>&1
  rc=$?
  check "render $args exits 1 with a message (rc $rc)" bash -c "[ $rc -eq 1 ] && grep -q 'prolit: error' log && test ! -e r_extreme"
done
python3 - "$src/scenes/demo/wine_cup.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
for k, v in (("cx", 1e308), ("fx", 1e-308)):
    t = dict(s); t["rig"] = dict(s["rig"]); t["rig"][k] = v
    for key in ("textures",):
        for name, tex in t.get(key, {}).items():
            tex["file"] = sys.argv[1].rsplit("/", 1)[0] + "/" + tex["file"]
    json.dump(t, open(f"rig_{k}.json", "w"))
PY
for k in cx fx; do
  "$prolit" render "rig_$k.json" --out "r_$k" >log 2>&1
  rc=$?
  check "scene rig $k extreme exits 1 naming the rig (rc $rc)" bash -c "[ $rc -eq 1 ] && grep -q 'rig' log"
done

# 5. validate cannot be fooled, and never hangs
tamper() {  # tamper <name> <shell commands run inside the copy>: validate must fail
  rm -rf "t_$1" && cp -r ds "t_$1" && (cd "t_$1" && eval "$2")
  timeout 60 "$prolit" validate "t_$1" >log 2>&1
  local rc=$?
  [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ]
}
check "validate: manifest frame list emptied" tamper empty_list "python3 -c \"import json;m=json.load(open('manifest.json'));m['frames']=[];json.dump(m,open('manifest.json','w'))\""
check "validate: manifest frame list shortened" tamper short_list "python3 -c \"import json;m=json.load(open('manifest.json'));m['frames']=m['frames'][:1];json.dump(m,open('manifest.json','w'))\""
check "validate: scenario.json edited" tamper scen_edit "python3 -c \"import json;s=json.load(open('scenario.json'));s['description']='x';json.dump(s,open('scenario.json','w'))\""
check "validate: scenario.json deleted" tamper scen_del "rm scenario.json"
check "validate: an extra frames/000099" tamper extra_frame "cp -r frames/000000 frames/000099"
check "validate: a leftover .dataset.json.partial-*" tamper leftover "cp dataset.json .dataset.json.partial-1234abcd"
check "validate: a frame file linked to /dev/zero (no hang)" tamper devzero "rm frames/000000/frame.json && ln -s /dev/zero frames/000000/frame.json"
check "validate: a frame file that is a FIFO (no hang)" tamper fifo "rm frames/000001/view_r0_c0.png && mkfifo frames/000001/view_r0_c0.png"
check "validate: rig.centre_view = 400000000" tamper centre "python3 -c \"import json;f=json.load(open('frames/000000/frame.json'));f['rig']['centre_view']=400000000;json.dump(f,open('frames/000000/frame.json','w'))\""
check "validate: a checksum line pointing outside the frame" tamper traversal "echo '0000000000000000000000000000000000000000000000000000000000000000  ../../dataset.json' >>frames/000000/checksums.sha256"
user_scenario '"cup"' "$mesh"
"$prolit" generate --scenario user.json --frames 1 --seed 1 --out ds_user >/dev/null 2>&1
check "a dataset with a user mesh validates" "$prolit" validate ds_user
rm -rf t_user && cp -r ds_user t_user && echo "comment x" >>t_user/models/cup.ply
check "validate: a user mesh in models/ edited" bash -c "! '$prolit' validate t_user >log 2>&1 && grep -q 'mesh_sha256' log"
rm -rf t_user && cp -r ds_user t_user && rm t_user/models/cup.ply
check "validate: a user mesh in models/ deleted" bash -c "! '$prolit' validate t_user >log 2>&1"
mkdir -p shards && "$prolit" generate --scenario user.json --frames 1 --seed 1 --out shards/a >/dev/null 2>&1
"$prolit" merge merged shards/a >/dev/null 2>&1
check "merge copies models/: the merged dataset validates and exports" bash -c "'$prolit' validate merged >/dev/null 2>&1 && '$prolit' export merged --format bop --out merged_bop >/dev/null 2>&1"

# 6. truncated or malformed meshes are refused before assimp sees them
python3 - <<'PY'
v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
f = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
head = "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n"
body = "".join("%d %d %d\n" % p for p in v) + "".join("4 %d %d %d %d\n" % q for q in f)
full = head + body
open("cube.ply", "w").write(full)
for pct in (5, 30, 60, 90, 99):
    open("cube_%d.ply" % pct, "w").write(full[: len(head) + len(body) * pct // 100])
open("cube_nocount.ply", "w").write(head + "".join("%d %d %d\n" % p for p in v) + "".join("%d %d %d %d\n" % q for q in f))
import struct
tri = struct.pack("<12fH", *([0.0] * 12), 0)
stl = b"\0" * 80 + struct.pack("<I", 10) + tri * 10
open("ten.stl", "wb").write(stl)
open("ten_cut.stl", "wb").write(stl[:-30])
asc = "solid s\n" + "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n" * 4 + "endsolid s\n"
open("half.stl", "w").write(asc[: len(asc) // 2])
PY
mesh_refused() {
  user_scenario '"cup"' "$tmp/work/$1"
  timeout 30 "$prolit" generate --scenario user.json --frames 1 --seed 1 --out "ds_m" >log 2>&1
  local rc=$?
  [ "$rc" -eq 1 ] && grep -q "$1" log && test ! -e ds_m
}
for pct in 5 30 60 90 99; do check "PLY cut to $pct% is refused (no hang, no partial mesh)" mesh_refused "cube_$pct.ply"; done
check "PLY faces missing their vertex count are refused (no assimp abort)" mesh_refused cube_nocount.ply
check "a binary STL cut short is refused" mesh_refused ten_cut.stl
check "half an ASCII STL is refused" mesh_refused half.stl

# 7. cluster: shard locks
small="$src/tests/generator/data/small.json"
"$prolit" generate --scenario "$small" --frames 20 --seed 2 --out ds_lock --threads 1 >/dev/null 2>&1 &
first=$!
for _ in $(seq 100); do [ -e ds_lock/manifests/.lock-shard-00000-of-00001 ] && break; sleep 0.1; done
"$prolit" generate --scenario "$small" --frames 20 --seed 2 --out ds_lock --threads 1 --resume >log 2>&1
rc=$?
wait "$first"
check "a second run of a running shard is refused, naming the lock (rc $rc)" bash -c "[ $rc -eq 1 ] && grep -q 'is being generated by' log"
check "and the first run finished a valid dataset" "$prolit" validate ds_lock
rm -rf ds_stale && "$prolit" generate --scenario base.json --frames 2 --seed 3 --out ds_stale --shard-index 0 --shard-count 2 >/dev/null 2>&1
echo "$(hostname) 999999" >ds_stale/manifests/.lock-shard-00001-of-00002
check "a stale lock of a dead process on this host is taken over" bash -c "'$prolit' generate --scenario base.json --frames 2 --seed 3 --out ds_stale --shard-index 1 --shard-count 2 >log 2>&1 && test -f ds_stale/manifest.json"
check "SLURM_CPUS_PER_TASK=-2 is refused" bash -c "! SLURM_CPUS_PER_TASK=-2 '$prolit' generate --scenario base.json --frames 1 --seed 1 --out ds_cpus >log 2>&1 && grep -q SLURM_CPUS_PER_TASK log"

# 8. scene JSON numbers are not coerced
scene_refused() {  # scene_refused <python expression editing dict s> <text>
  python3 - "$src/scenes/demo/wine_cup.json" "$1" <<'PY'
import json, sys, os
s = json.load(open(sys.argv[1]))
base = os.path.dirname(sys.argv[1])
for tex in s.get("textures", {}).values():
    tex["file"] = os.path.join(base, tex["file"])
exec(sys.argv[2])
json.dump(s, open("edited.json", "w"))
PY
  "$prolit" render edited.json --width 8 --height 8 --out r_edit >log 2>&1
  local rc=$?
  [ "$rc" -eq 1 ] && grep -q "$2" log && test ! -e r_edit
}
check "scene width 32.5 is refused" scene_refused "s['rig']['width'] = 32.5" "width"
check "scene seed -1 is refused" scene_refused "s['seed'] = -1" "seed"
check "scene intensity 1e308 is refused" scene_refused "s['lights'][0]['intensity'] = 1e308" "intensity"
check "a zero box size is refused" scene_refused "s['objects'][1]['shape']['size'] = [0, 0.03, 0.8]" "size"
check "instance_id 0 is refused" scene_refused "s['objects'][0]['instance_id'] = 0" "instance_id"

# 9. a contact sheet's --out: one PNG file, checked before anything is rendered; a symlink is
#    replaced, its target never written
sheet() { "$prolit" render --scenario "$src/tests/generator/data/tiny.json" --contact-sheet 1 "$@"; }
echo keep >sheet_existing.png
check "contact sheet onto an existing file without --overwrite is refused" refused log "exists (use --overwrite)" sheet --out sheet_existing.png
check "and the file is kept" grep -qx keep sheet_existing.png
mkdir -p sheet_dir
check "contact sheet --out a folder is refused" refused log "is a folder" sheet --out sheet_dir --overwrite
check "contact sheet --out . is refused" refused log "is a folder" sheet --out . --overwrite
check "contact sheet --out without .png is refused" refused log "ending in .png" sheet --out sheet.txt
check "contact sheet --out in a missing folder is refused" refused log "does not exist" sheet --out nowhere/sheet.png
echo secret >sheet_target.txt
ln -sf "$PWD/sheet_target.txt" sheet_link.png
check "contact sheet --out a symlink with --overwrite replaces the link" bash -c "sheet() { \"$prolit\" render --scenario \"$src/tests/generator/data/tiny.json\" --contact-sheet 1 \"\$@\"; }; sheet --out sheet_link.png --overwrite >/dev/null 2>&1 && test ! -L sheet_link.png"
check "and never writes through it" grep -qx secret sheet_target.txt
check "nothing partial is left" bash -c "! ls -a | grep -q partial"

# 10. numbers that would switch a check off: NaN and infinity in any floating-point option, a
#     negative seed (CLI11 would wrap it to 2^64 - 1)
check "generate --seed -1 is refused" refused log "must not be negative" "$prolit" generate --scenario base.json --frames 1 --seed -1 --out ds_neg
check "render --hfov nan is refused" refused log "not a finite number" rend --out r_nan --hfov nan
check "render --baseline 1e999 (infinity) is refused" refused log "not a finite number: 1e999" rend --out r_inf --baseline 1e999
check "eval --tolerance nan is refused before anything runs" refused log "not a finite number" "$prolit" eval --dataset ds --out e_nan --baseline "$PWD/keep.txt" --tolerance nan
check "eval --stop-score inf is refused" refused log "not a finite number: inf" "$prolit" eval --dataset ds --out e_inf --stop-score inf
check "generate --frames 010 (octal 8 to CLI11) is refused" refused log "no leading zeros" "$prolit" generate --scenario base.json --frames 010 --seed 1 --out ds_oct
check "render --png-level 6.5 is refused as no integer" refused log "not an integer" rend --out r_png --png-level 6.5
check "...and none of them left an output" bash -c "test ! -e ds_neg && test ! -e r_nan && test ! -e r_inf && test ! -e e_nan && test ! -e e_inf && test ! -e ds_oct && test ! -e r_png"

# 10b. options blamed only when the user gave them; what a kill -9 left is cleaned up
check "render --scenario --quality default --integrator path renders (the preset's cache values are not blamed)" \
  bash -c "'$prolit' render --scenario '$src/tests/generator/data/tiny.json' --quality default --integrator path --spp 1 --centre-view-only --out r_path >log 2>&1 && test -f r_path/frame.json"
check "render --scenario --integrator path --cache-spacing 3 is refused naming it" refused log "--cache-spacing" "$prolit" render --scenario "$src/tests/generator/data/tiny.json" --integrator path --cache-spacing 3 --out r_path2
me="$(hostname) $(cat /proc/sys/kernel/random/boot_id)"
mkdir .mine.partial-0badf00d && echo "$me 999999999 1" >.mine.partial-0badf00d.owner && echo x >.mine.partial-0badf00d/view.png
mkdir .mine.partial-0000cafe && echo "$me $$ $(cut -d' ' -f22 /proc/$$/stat)" >.mine.partial-0000cafe.owner
mkdir .mine.partial-0000beef && echo "another-host $(cat /proc/sys/kernel/random/boot_id) 999999999 1" >.mine.partial-0000beef.owner
check "a staging folder whose writer is gone (kill -9) is removed by the next run of the same output" \
  bash -c "rend --out mine --overwrite >/dev/null 2>&1 && test ! -e .mine.partial-0badf00d && test ! -e .mine.partial-0badf00d.owner"
check "...and one whose writer still runs is left alone" test -d .mine.partial-0000cafe
check "...and one written on another host is left alone" test -d .mine.partial-0000beef
mkdir decoy_stale && echo canary >decoy_stale/canary.txt && ln -s "$PWD/decoy_stale" .mine.partial-0000dead && echo "$me 999999999 1" >.mine.partial-0000dead.owner
check "a staging-named link to another folder, with a dead owner, is never followed or removed" \
  bash -c "rend --out mine --overwrite >/dev/null 2>&1 && test -L .mine.partial-0000dead && grep -qx canary decoy_stale/canary.txt"
rm -f .mine.partial-0000dead .mine.partial-0000dead.owner
rm -rf .mine.partial-0000cafe .mine.partial-0000cafe.owner .mine.partial-0000beef .mine.partial-0000beef.owner
check "render --no-labels (an empty labels/ folder) can be overwritten by its own command" \
  bash -c "rend --out nolab --no-labels >/dev/null 2>&1 && rend --out nolab --no-labels --overwrite >/dev/null 2>&1 && test -d nolab/labels"

# 11. generation never depends on the clock: the same seed gives the same bytes while another
#     process keeps both cores busy (physics is budgeted by work, not seconds)
"$prolit" generate --scenario "$src/tests/generator/data/small.json" --frames 2 --seed 11 --out quiet --threads 2 >/dev/null 2>&1
hog() { for _ in 1 2 3 4; do (while :; do :; done) & done; }
hog
"$prolit" generate --scenario "$src/tests/generator/data/small.json" --frames 2 --seed 11 --out loaded --threads 2 >/dev/null 2>&1
kill $(jobs -p) 2>/dev/null
wait 2>/dev/null
check "a dataset generated beside a CPU hog is byte-identical to one generated on a quiet machine" \
  bash -c "cd quiet && find frames -type f | sort | xargs sha256sum >../quiet.sha && cd ../loaded && sha256sum -c --quiet ../quiet.sha && test -s ../quiet.sha"

[ "$fails" -eq 0 ] && echo "all abuse checks passed" || echo "$fails abuse checks failed"
exit "$fails"
