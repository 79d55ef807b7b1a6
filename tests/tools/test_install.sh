#!/usr/bin/env bash
# `cmake --install` of the build tree into a fresh prefix, then: the installed prolit runs from the
# prefix and finds its bundled data there (not in the source tree), and a separate CMake project
# builds against the installed package with find_package(prolit) and runs.
# Usage: test_install.sh PROLIT_BINARY SOURCE_DIR (the binary's build tree is installed)
set -u
source "$(dirname "$0")/check_lib.sh"
build=$(dirname "$(dirname "$prolit")")
prefix="$tmp/prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" 2>&1
rc=$?
check "cmake --install succeeds" test $rc -eq 0
[ $rc -eq 0 ] || cat "$tmp/install.log"
check "executable installed" test -x "$prefix/bin/prolit"
check "bundled data installed with the source layout" test -f "$prefix/share/prolit/scenes/demo/wine_cup.json" -a -f "$prefix/share/prolit/assets/textures/table_checker.png" -a -f "$prefix/share/prolit/assets/models/lit-s/model.json"
check "headers installed" test -f "$prefix/include/prolit/core/rig.h" -a -f "$prefix/include/prolit/generator/frame_pipeline.h" -a -f "$prefix/include/prolit/version.h"
check "CMake package installed" test -f "$prefix/lib/cmake/prolit/prolitConfig.cmake" -a -f "$prefix/lib/cmake/prolit/prolitTargets.cmake"

# The installed prolit's default scenario comes from PREFIX/share/prolit: mark the installed copy
# and look for the mark in what `generate` copies into the dataset.
scn="$prefix/share/prolit/scenes/scenarios/prolit.json"
sed -i 's|"description": "|"description": "INSTALLED COPY. |' "$scn"
(cd "$tmp" && env -u PROLIT_DATA_DIR "$prefix/bin/prolit" generate --frames 1 --seed 2 --out "$tmp/ds" --threads 2 >"$tmp/gen.log" 2>&1)
check "installed prolit generates with its default scenario" test -f "$tmp/ds/manifest.json"
[ -f "$tmp/ds/manifest.json" ] || cat "$tmp/gen.log"
check "...which it found in PREFIX/share/prolit, not in the source tree" grep -q "INSTALLED COPY" "$tmp/ds/scenario.json"
PROLIT_DATA_DIR="$tmp/nowhere" "$prefix/bin/prolit" generate --frames 1 --out "$tmp/ds2" >"$tmp/nodata.log" 2>&1
check "a PROLIT_DATA_DIR without the data is refused, naming it" bash -c "grep -q 'nowhere/scenes/scenarios/prolit.json' '$tmp/nodata.log' && test ! -e '$tmp/ds2'"

cmake -S "$src/tests/install" -B "$tmp/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" >"$tmp/configure.log" 2>&1
rc=$?
check "a consumer project configures with find_package(prolit)" test $rc -eq 0
[ $rc -eq 0 ] || tail -30 "$tmp/configure.log"
cmake --build "$tmp/consumer" >"$tmp/build.log" 2>&1
rc=$?
check "...builds against the installed libraries" test $rc -eq 0
[ $rc -eq 0 ] || tail -30 "$tmp/build.log"
"$tmp/consumer/prolit_consumer" >"$tmp/run.log" 2>&1
rc=$?
check "...and runs (renders a frame of the installed scenario)" test $rc -eq 0
cat "$tmp/run.log"
echo "$fails failure(s)"
exit $((fails > 0))
