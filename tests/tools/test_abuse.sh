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
check "export --overwrite of a folder prolit did not write is refused" refused log "does not look like prolit output" "$prolit" export ds --format coco --out foreign --overwrite
check "the dataset, its neighbours and the foreign folder are intact" bash -c "test -f ds/manifest.json && test -f keep.txt && test -f foreign/notes.txt"
check "export writes a marked folder" bash -c "'$prolit' export ds --format coco --out coco >/dev/null 2>&1 && test -f coco/prolit-export.json"
check "export --overwrite replaces its own earlier export" bash -c "'$prolit' export ds --format coco --out coco --overwrite >/dev/null 2>&1 && test -f coco/prolit-export.json"
check "render --out . --overwrite is refused" refused log "working directory" "$prolit" render "$src/scenes/demo/wine_cup.json" --width 8 --height 8 --out . --overwrite
check "render --overwrite of a non-frame folder is refused" refused log "does not look like prolit output" "$prolit" render "$src/scenes/demo/wine_cup.json" --width 8 --height 8 --out foreign --overwrite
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

[ "$fails" -eq 0 ] && echo "all abuse checks passed" || echo "$fails abuse checks failed"
exit "$fails"
