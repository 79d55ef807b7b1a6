#!/usr/bin/env bash
# Golden bytes: a demo render, a scenario render, a contact sheet, a small generated dataset with
# its preview and all five exports, and `prolit assets` hash to the SHA-256 list committed in
# tests/golden/outputs.sha256 (regenerated 2026-12-24 when the physics work budget replaced the wall clock: the scenario render's first drop goes over it and is redrawn). A refactor that should not
# change outputs must keep this green; a change that means to alter them regenerates the list with
#   PROLIT_GOLDEN_UPDATE=1 bash tests/tools/test_golden.sh BUILD/tools/prolit .
# and says why in its commit. Files that record wall-clock time or the program version (the output
# manifest prolit-output.json names it) are left out
# (listed in `volatile` below); everything else must match byte for byte.
# Usage: test_golden.sh PROLIT_BINARY SOURCE_DIR
set -u
source "$(dirname "$0")/check_lib.sh"
golden="$src/tests/golden/outputs.sha256"
out="$tmp/golden"
mkdir -p "$out"
run() { "$prolit" "$@" >>"$tmp/log" 2>&1 || { echo "FAIL - prolit $*"; cat "$tmp/log"; exit 1; }; }
# frame.json records the scene path as given: relative paths from the source tree keep it the same
# in every clone.
cd "$src"
run render scenes/demo/wine_cup.json --out "$out/demo" --width 64 --height 48 --spp 2 --exr --threads 2
run render --scenario scenes/scenarios/prolit.json --seed 1 --frame 2 --out "$out/scenario" --threads 2
run generate --scenario "$src/tests/generator/data/small.json" --frames 3 --seed 5 --out "$out/dataset" --threads 2
run render --scenario "$src/scenes/scenarios/prolit.json" --seed 3 --frame 0 --contact-sheet 3 --out "$out/sheet.png" --threads 2
run preview "$out/dataset" --out "$out/preview"
run assets --out "$out/assets" --segments 32 --points 256
for f in bop coco ndds hci webdataset; do
  run export "$out/dataset" --format $f --out "$out/export_$f" --frames-per-scene 2 --frames-per-shard 2
done
# Time and version fields (not outputs of the computation).
volatile='(^|/)(prolit-export\.json|prolit-output\.json|dataset\.json|generate\.log|timing\.json)$'
(cd "$out" && find . -type f | LC_ALL=C sort | grep -vE "$volatile" | xargs -d '\n' sha256sum) >"$tmp/actual.sha256"
if [ "${PROLIT_GOLDEN_UPDATE:-0}" = 1 ]; then
  cp "$tmp/actual.sha256" "$golden"
  echo "updated $golden ($(wc -l <"$golden") files)"
  exit 0
fi
check "golden list exists" test -s "$golden"
if ! diff "$golden" "$tmp/actual.sha256" >"$tmp/diff"; then
  echo "FAIL - outputs differ from $golden:"
  cat "$tmp/diff" | head -400
  fails=$((fails + 1))
else
  echo "ok   - $(wc -l <"$golden") output files byte-identical to the golden list"
fi
[ "$fails" -eq 0 ] && echo "all golden checks passed"
exit $((fails > 0))
