#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine (run as root, or with sudo available):
#   bash tools/setup.sh demo   install what is missing, build (Release), render the demo scene,
#                              generate, validate and preview a small dataset of the bundled scenario
#                              and segment it with the bundled LIT-S network
#   bash tools/setup.sh test   install what is missing, build Release and ASan+UBSan, run all tests
# Idempotent: packages already present are not reinstalled; builds are incremental.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-demo}
jobs=$(nproc)

packages=(build-essential cmake ninja-build pkg-config
  libembree-dev libopenimageio-dev openimageio-tools libopenexr-dev libassimp-dev assimp-testmodels
  libtinygltf-dev libeigen3-dev libtbb-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libbullet-dev libgtest-dev libgmock-dev libbenchmark-dev libnanoflann-dev libtorch-dev)
# The test command also runs a one-node Slurm cluster (tests/tools/test_slurm.sh).
if [ "$mode" = test ]; then packages+=(slurm-wlm munge); fi
missing=()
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
if ! dpkg-query -W -f='${Status}' blender-data 2>/dev/null | grep -q "install ok installed"; then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  echo "setup: installing blender-data (HDR maps for scenes/scenarios/prolit-hdri.json)"
  { $sudo_cmd apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends blender-data; } ||
    echo "setup: blender-data could not be installed; scenes/scenarios/prolit-hdri.json will be refused until it is"
fi

build() {  # build <dir> <extra cmake args...>
  local dir=$1
  shift
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >"$dir/configure.log" 2>&1 || { cat "$dir/configure.log"; exit 1; }
  cmake --build "$dir" -j "$jobs"
}

case "$mode" in
  demo)
    mkdir -p build
    build build -DPROLIT_BUILD_TESTS=OFF
    rm -rf out/demo out/dataset
    ./build/tools/prolit render scenes/demo/wine_cup.json --out out/demo
    # The main job on the bundled ProLIT scenario: a small dataset (one 8-frame sequence), checked and previewed.
    ./build/tools/prolit generate --scenario scenes/scenarios/prolit.json --frames 8 --seed 1 --out out/dataset
    ./build/tools/prolit validate out/dataset
    ./build/tools/prolit preview out/dataset
    # The bundled LIT-S network (assets/models/lit-s) on the dataset: segmentation, votes, overlays.
    rm -rf out/segment
    ./build/tools/prolit segment out/dataset --out out/segment
    echo "demo light field (25 views, labels, frame.json): $(pwd)/out/demo"
    echo "demo dataset (8 ProLIT frames, manifest, checksums): $(pwd)/out/dataset, preview: $(pwd)/out/dataset/preview/index.html"
    echo "stage-1 network on it (bundled LIT-S): $(pwd)/out/segment/frames/*/overlay.png"
    ;;
  test)
    mkdir -p build build-asan
    build build
    (cd build && ctest --output-on-failure -j "$jobs")
    # Sanitizer build of the tests: ASan + UBSan, any report fails the run. It leaves libtorch out
    # (PROLIT_WITH_TORCH defaults to OFF there: Debian's libtorch has no sanitizer build), so the
    # network's tests (label torch) run in the Release pass above only.
    build build-asan -DPROLIT_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
    (cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
      ctest --output-on-failure -j "$jobs" -LE "slow|cluster|install")
    echo "setup: all tests passed (Release and ASan+UBSan)"
    ;;
  *)
    echo "usage: bash tools/setup.sh demo|test" >&2
    exit 2
    ;;
esac
