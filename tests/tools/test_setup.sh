#!/usr/bin/env bash
# The README's two commands in the order a newcomer runs them: `setup.sh demo` configures its build
# folder without tests; `setup.sh test` afterwards must reconfigure that same folder with the tests
# and libtorch on (CMake keeps cached options otherwise, and the Release pass then found no tests),
# and its sanitizer folder must be configured with tests, ASan+UBSan and without libtorch. Configures
# only (PROLIT_SETUP_CONFIGURE_ONLY=1) into scratch folders; nothing is built. That a pass which
# finds fewer tests than expected fails is setup.sh's own check on the built folders (run_pass).
# Usage: test_setup.sh PROLIT_BINARY SOURCE_DIR
set -u
source "$(dirname "$0")/check_lib.sh"
count() { (cd "$1" && shift && ctest -N "$@" | sed -n 's/^Total Tests: *//p'); }
setup() { PROLIT_SETUP_BUILD_DIR="$tmp/build" PROLIT_SETUP_ASAN_DIR="$tmp/build-asan" PROLIT_SETUP_CONFIGURE_ONLY=1 bash "$src/tools/setup.sh" "$@" >>"$tmp/log" 2>&1; }
cached() { grep -qx "$2" "$1/CMakeCache.txt"; }
check "setup.sh demo configures" setup demo
check "the demo's build folder registers no tests (PROLIT_BUILD_TESTS=OFF)" test "$(count "$tmp/build")" = 0
check "setup.sh test configures after the demo" setup test
# Configured, not built: GoogleTest's tests are discovered at build time, so the counts here are the
# script tests and one placeholder per test program; setup.sh itself compares the built passes.
release=$(count "$tmp/build")
check "the test command turned the demo's folder's tests on ($release tests before discovery)" test "${release:-0}" -gt 5
check "...with the options it needs in the cache" bash -c "$(declare -f cached); cached '$tmp/build' 'PROLIT_BUILD_TESTS:BOOL=ON' && cached '$tmp/build' 'PROLIT_WITH_TORCH:BOOL=ON' && cached '$tmp/build' 'PROLIT_SANITIZE:BOOL=OFF'"
check "the Release folder registers the network's tests (label torch)" test "$(count "$tmp/build" -L torch)" -gt 0
check "the sanitizer folder is configured for ASan+UBSan without libtorch, with tests" bash -c "$(declare -f cached); cached '$tmp/build-asan' 'PROLIT_SANITIZE:BOOL=ON' && cached '$tmp/build-asan' 'PROLIT_WITH_TORCH:BOOL=OFF' && cached '$tmp/build-asan' 'PROLIT_BUILD_TESTS:BOOL=ON'"
check "setup.sh demo after the test command configures again" setup demo
check "and the test command then configures it with the tests again" setup test
check "... all $release of them" test "$(count "$tmp/build")" = "$release"
[ "$fails" -eq 0 ] || cat "$tmp/log"
[ "$fails" -eq 0 ] && echo "all setup checks passed"
exit $((fails > 0))
