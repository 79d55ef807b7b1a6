#!/usr/bin/env bash
# End-to-end checks of `prolit generate / merge / validate` on a small scenario: shards and thread
# counts give byte-identical datasets, a kill -9 mid-run loses only frames in flight and --resume
# completes the dataset to the same bytes, validate catches corruption, bad output folders fail.
set -u
source "$(dirname "$0")/check_lib.sh"
scn="$src/tests/generator/data/small.json"
gen() { "$prolit" generate --scenario "$scn" --frames 10 --seed 11 "$@" >/dev/null 2>&1; }
same_dataset() {  # frames/, dataset.json, scenario.json and manifest.json identical
  diff -r "$1/frames" "$2/frames" >/dev/null && cmp -s "$1/manifest.json" "$2/manifest.json" &&
    cmp -s "$1/dataset.json" "$2/dataset.json" && cmp -s "$1/scenario.json" "$2/scenario.json"
}

gen --out "$tmp/one" --threads 2
check "one-process dataset is valid" "$prolit" validate "$tmp/one"
check "every frame verifies with sha256sum -c" bash -c "cd '$tmp/one/frames' && for d in */; do (cd \$d && sha256sum -c --quiet checksums.sha256) || exit 1; done"

gen --out "$tmp/sharded" --shard-index 2 --shard-count 3 --threads 1
gen --out "$tmp/sharded" --shard-index 0 --shard-count 3 --threads 2
check "manifest waits for the missing shard" test ! -e "$tmp/sharded/manifest.json"
check "a rerun of one Slurm task without --shard-count in an empty folder is refused" bash -c "! SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_MIN=3 SLURM_ARRAY_TASK_MAX=3 SLURM_ARRAY_TASK_COUNT=1 '$prolit' generate --scenario '$scn' --frames 10 --seed 11 --out '$tmp/rerun' >'$tmp/rerun.log' 2>&1 && grep -q 'pass --shard-count' '$tmp/rerun.log'"
# A rerun of task 1 alone (sbatch --array=1): the index is the task id, the count the dataset's.
SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=1 SLURM_ARRAY_TASK_COUNT=1 gen --out "$tmp/sharded"
check "3 shards (one a Slurm rerun of task 1 alone) equal one process byte for byte" same_dataset "$tmp/one" "$tmp/sharded"

# The appearance block (render quality and a camera sensor per sequence, noise per frame and view,
# JPEG) keeps the bytes independent of sharding and threads too, and every frame records its draw.
python3 -c "
import json
s=json.load(open('$scn'))
s['appearance']={'render':{'spp':[1,2]},'sensor':{'shot_noise':[0.001,0.003],'read_noise':[0,0.01],'blur_sigma_px':[0,0.8],'vignetting':[0,0.3],
  'srgb_probability':0.5,'gamma':[1.8,2.6],'jpeg_probability':0.5,'jpeg_quality':[60,90]}}
json.dump(s,open('$tmp/look.json','w'))"
"$prolit" generate --scenario "$tmp/look.json" --frames 6 --seed 3 --out "$tmp/look_one" --threads 1 >/dev/null 2>&1
"$prolit" generate --scenario "$tmp/look.json" --frames 6 --seed 3 --out "$tmp/look_sharded" --shard-index 1 --shard-count 2 --threads 2 >/dev/null 2>&1
"$prolit" generate --scenario "$tmp/look.json" --frames 6 --seed 3 --out "$tmp/look_sharded" --shard-index 0 --shard-count 2 --threads 2 >/dev/null 2>&1
check "with appearance randomisation, 2 shards on 2 threads equal one process on 1 thread byte for byte" same_dataset "$tmp/look_one" "$tmp/look_sharded"
check "every frame records its appearance draw, and sequences differ" python3 -c "
import json,sys
a=[json.load(open('$tmp/look_one/frames/%06d/frame.json'%k))['sample']['appearance'] for k in range(6)]
sys.exit(0 if all('sensor' in x and 'render' in x for x in a) and a[0]!=a[4] and a[0]==a[1] else 1)"
gen --out "$tmp/a" --shard-index 0 --shard-count 2
gen --out "$tmp/b" --shard-index 1 --shard-count 2
"$prolit" merge "$tmp/merged" "$tmp/a" "$tmp/b" >/dev/null
check "shards in separate folders merge to the one-process dataset" same_dataset "$tmp/one" "$tmp/merged"

# kill -9 while frames are being written, then resume.
"$prolit" generate --scenario "$scn" --frames 10 --seed 11 --out "$tmp/killed" --threads 1 >/dev/null 2>&1 &
pid=$!
for i in $(seq 200); do
  [ "$(ls "$tmp/killed/frames" 2>/dev/null | wc -l)" -ge 3 ] && break
  sleep 0.05
done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
complete=1
for d in "$tmp/killed/frames"/*/; do
  [ -d "$d" ] || continue
  (cd "$d" && sha256sum -c --quiet checksums.sha256 >/dev/null 2>&1) || complete=0
done
check "after kill -9 every visible frame is complete" test "$complete" = 1
check "after kill -9 validate reports the dataset incomplete" bash -c "! '$prolit' validate '$tmp/killed' >/dev/null 2>&1"
check "rerun without --resume refuses to overwrite" bash -c "! '$prolit' generate --scenario '$scn' --frames 10 --seed 11 --out '$tmp/killed' >/dev/null 2>&1"
gen --out "$tmp/killed" --resume
check "--resume completes the dataset to the same bytes" same_dataset "$tmp/one" "$tmp/killed"
check "no leftovers of the interrupted frame" bash -c "! ls -a '$tmp/killed/frames' | grep -q partial"

out=$("$prolit" generate --scenario "$scn" --frames 10 --seed 12 --out "$tmp/one" --resume 2>&1)
check "another seed into the same folder names the conflict" grep -q "holds a different dataset" <<<"$out"

# --png-level: other bytes, same pixels, and part of the dataset's identity.
gen --out "$tmp/level1" --png-level 1 --threads 2
check "a --png-level 1 dataset is valid" "$prolit" validate "$tmp/level1"
check "dataset.json records png_level 1, and the default dataset has no png_level" \
  bash -c "grep -q '\"png_level\": 1' '$tmp/level1/dataset.json' && ! grep -q png_level '$tmp/one/dataset.json'"
check "--png-level 1 changes the PNG bytes" bash -c "! cmp -s '$tmp/one/frames/000003/view_r0_c0.png' '$tmp/level1/frames/000003/view_r0_c0.png'"
check "--png-level 1 keeps the pixels (idiff)" idiff -q -fail 0 "$tmp/one/frames/000003/view_r0_c0.png" "$tmp/level1/frames/000003/view_r0_c0.png"
out=$("$prolit" generate --scenario "$scn" --frames 10 --seed 11 --out "$tmp/level1" --resume 2>&1)
check "--resume at another PNG level names the conflict" grep -q "holds a different dataset" <<<"$out"
check "--png-level 10 is refused" bash -c "! '$prolit' generate --scenario '$scn' --frames 1 --png-level 10 --out '$tmp/level10' >/dev/null 2>&1 && test ! -e '$tmp/level10'"

# A shard's --resume must not touch another shard's in-flight frames (hidden .NNNNNN.partial-*).
mkdir -p "$tmp/inflight/frames/.000009.partial-deadbeef"
gen --out "$tmp/inflight" --shard-index 0 --shard-count 2 --resume
check "resume of shard 0 leaves shard 1's in-flight frame alone" test -d "$tmp/inflight/frames/.000009.partial-deadbeef"
gen --out "$tmp/inflight" --shard-index 1 --shard-count 2 --resume
check "resume of shard 1 removes its own leftover" test ! -e "$tmp/inflight/frames/.000009.partial-deadbeef"
check "scenario given by another path gives the same dataset" bash -c "cd '$src/tests/generator' && '$prolit' generate --scenario data/small.json --frames 10 --seed 11 --out '$tmp/relpath' >/dev/null 2>&1 && diff -r '$tmp/one/frames' '$tmp/relpath/frames' >/dev/null && cmp -s '$tmp/one/dataset.json' '$tmp/relpath/dataset.json'"

cp -r "$tmp/one" "$tmp/corrupt"
printf 'x' >> "$tmp/corrupt/frames/000004/view_r2_c2.png"
out=$("$prolit" validate "$tmp/corrupt" 2>&1)
rc=$?
check "validate exits 1 on a corrupted file" test "$rc" = 1
check "validate names the frame and the file" grep -q "frame 4: view_r2_c2.png does not match its checksum" <<<"$out"

touch "$tmp/plainfile"
out=$("$prolit" generate --scenario "$scn" --frames 2 --out "$tmp/plainfile/ds" 2>&1)
rc=$?
check "unwritable output folder fails with exit 1" test "$rc" = 1
check "unwritable output folder is named" grep -q "plainfile/ds" <<<"$out"

echo "$fails failure(s)"
exit $((fails > 0))
