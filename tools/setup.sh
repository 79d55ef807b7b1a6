#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine (run as root, or with sudo available):
#   bash tools/setup.sh demo   install what is missing, build (Release), render the demo scene,
#                              generate, validate and preview a small dataset of the bundled scenario
#                              and segment it with the bundled LIT-S network
#   bash tools/setup.sh test   install what is missing, build Release and ASan+UBSan, run all tests
# Idempotent: packages already present are not reinstalled; builds are incremental.
set -euo pipefail
# A failing command inside $(...) (run_pass below) must stop the script too, not only outside it.
shopt -s inherit_errexit
cd "$(dirname "$0")/.."
mode=${1:-demo}
jobs=$(nproc)

packages=(build-essential cmake ninja-build pkg-config
  libembree-dev libopenimageio-dev openimageio-tools libopenexr-dev libassimp-dev assimp-testmodels
  libtinygltf-dev libeigen3-dev libtbb-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libbullet-dev libgtest-dev libgmock-dev libbenchmark-dev libnanoflann-dev libtorch-dev
  mate-backgrounds)
# mate-backgrounds: the photographs (GPL-2+) the bundled scenario's texture randomisation draws from
# (scenes/scenarios/prolit.json "textures"; without them that scenario is refused, naming the package).
# The test command also runs a one-node Slurm cluster (tests/tools/test_slurm.sh).
if [ "$mode" = test ]; then packages+=(slurm-wlm munge); fi
missing=()
# PROLIT_SETUP_CONFIGURE_ONLY=1 (tests/tools/test_setup.sh) configures only: nothing is installed.
[ "${PROLIT_SETUP_CONFIGURE_ONLY:-0}" = 1 ] && packages=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# Optional data: the CC0 HDR maps of scenes/scenarios/prolit-hdri.json (Debian's blender-data). Its
# absence only makes that scenario refuse to load, naming the package; nothing else needs it.
if [ "${PROLIT_SETUP_CONFIGURE_ONLY:-0}" != 1 ] && ! dpkg-query -W -f='${Status}' blender-data 2>/dev/null | grep -q "install ok installed"; then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  echo "setup: installing blender-data (HDR maps for scenes/scenarios/prolit-hdri.json)"
  { $sudo_cmd apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends blender-data; } ||
    echo "setup: blender-data could not be installed; scenes/scenarios/prolit-hdri.json will be refused until it is"
fi

# Every command sets every option it relies on, whatever an earlier configure left in a folder's
# CMake cache: `demo` then `test` in one clone (the README's order) must build and run the whole suite.
release_options=(-DCMAKE_BUILD_TYPE=Release -DPROLIT_SANITIZE=OFF -DPROLIT_WITH_TORCH=ON)
asan_options=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DPROLIT_SANITIZE=ON -DPROLIT_WITH_TORCH=OFF -DPROLIT_BUILD_TESTS=ON)
# PROLIT_SETUP_BUILD_DIR / PROLIT_SETUP_ASAN_DIR name the build folders (default build, build-asan);
# PROLIT_SETUP_CONFIGURE_ONLY=1 stops after configuring (tests/tools/test_setup.sh uses both).
release_dir=${PROLIT_SETUP_BUILD_DIR:-build}
asan_dir=${PROLIT_SETUP_ASAN_DIR:-build-asan}
configure_only=${PROLIT_SETUP_CONFIGURE_ONLY:-0}

build() {  # build <dir> <cmake args...>
  local dir=$1
  shift
  mkdir -p "$dir"
  cmake -S . -B "$dir" -G Ninja "$@" >"$dir/configure.log" 2>&1 || { cat "$dir/configure.log"; exit 1; }
  [ "$configure_only" = 1 ] && return 0
  cmake --build "$dir" -j "$jobs"
}

# The number of tests ctest finds in <dir> with the extra ctest arguments (labels).
count_tests() {
  local dir=$1
  shift
  (cd "$dir" && ctest -N "$@" | sed -n 's/^Total Tests: *//p')
}

# Runs one pass; a pass that finds no test, or fewer than <expected>, fails (never "all passed").
run_pass() {  # run_pass <dir> <name> <expected> <ctest args...>
  local dir=$1 name=$2 expected=$3
  shift 3
  local found
  found=$(count_tests "$dir" "$@")
  if [ -z "$found" ] || [ "$found" -lt 1 ] || [ "$found" -lt "$expected" ]; then
    echo "setup: the $name pass finds ${found:-no} tests, expected at least $expected: refusing to report success" >&2
    exit 1
  fi
  # ctest's report goes to stderr: stdout carries only the count, for the summary.
  (cd "$dir" && env "${pass_env[@]}" ctest --output-on-failure --no-tests=error -j "$jobs" "$@") >&2 || exit 1
  echo "$found"
}

case "$mode" in
  demo)
    build "$release_dir" "${release_options[@]}" -DPROLIT_BUILD_TESTS=OFF
    [ "$configure_only" = 1 ] && exit 0
    rm -rf out/demo out/dataset
    ./"$release_dir"/tools/prolit render scenes/demo/wine_cup.json --out out/demo
    # The main job on the bundled ProLIT scenario: a small dataset (one 8-frame sequence), checked and previewed.
    ./"$release_dir"/tools/prolit generate --scenario scenes/scenarios/prolit.json --frames 8 --seed 1 --out out/dataset
    ./"$release_dir"/tools/prolit validate out/dataset
    ./"$release_dir"/tools/prolit preview out/dataset
    # The bundled LIT-S network (assets/models/lit-s) on the dataset: segmentation, votes, overlays.
    rm -rf out/segment
    ./"$release_dir"/tools/prolit segment out/dataset --out out/segment
    echo "demo light field (25 views, labels, frame.json): $(pwd)/out/demo"
    echo "demo dataset (8 ProLIT frames, manifest, checksums): $(pwd)/out/dataset, preview: $(pwd)/out/dataset/preview/index.html"
    echo "stage-1 network on it (bundled LIT-S): $(pwd)/out/segment/frames/*/overlay.png"
    ;;
  test)
    build "$release_dir" "${release_options[@]}" -DPROLIT_BUILD_TESTS=ON
    # Sanitizer build of the tests: ASan + UBSan, any report fails the run. It leaves libtorch out
    # (Debian's libtorch has no sanitizer build), so the network's tests (label torch) run in the
    # Release pass only; the slow, cluster (Slurm) and install tests also run there only.
    build "$asan_dir" "${asan_options[@]}"
    [ "$configure_only" = 1 ] && exit 0
    pass_env=()
    release_total=$(count_tests "$release_dir")
    torch_total=$(count_tests "$release_dir" -L torch)
    if [ "${torch_total:-0}" -lt 1 ]; then
      echo "setup: the Release build registers no network (torch) tests: libtorch is missing from it" >&2
      exit 1
    fi
    excluded='slow|cluster|install|torch'
    asan_expected=$(count_tests "$release_dir" -LE "$excluded")
    release_ran=$(run_pass "$release_dir" Release "$release_total")
    pass_env=(ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1)
    asan_ran=$(run_pass "$asan_dir" ASan+UBSan "$asan_expected" -LE "$excluded")
    echo "setup: all tests passed: Release $release_ran tests (of them $torch_total network tests, label torch);" \
      "ASan+UBSan $asan_ran tests (the Release pass's $asan_expected without the labels slow, cluster, install and torch:" \
      "libtorch has no sanitizer build, and the slow, Slurm and install tests repeat Release work)"
    ;;
  *)
    echo "usage: bash tools/setup.sh demo|test" >&2
    exit 2
    ;;
esac
