#!/usr/bin/env bash
# Sets up, builds fishproj (warnings as errors) and runs the whole test suite.
#   bash scripts/test.sh             # build/ , Release
#   bash scripts/test.sh --sanitize  # build-asan/ , AddressSanitizer + UndefinedBehaviorSanitizer
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup_models.sh
build=build
# Every option set here explicitly: build/ may hold a cache from scripts/demo.sh, which turns the
# tests off.
args=(-DCMAKE_BUILD_TYPE=Release -DFISHPROJ_WERROR=ON -DFISHPROJ_BUILD_TESTS=ON
      -DFISHPROJ_BUILD_EXAMPLES=ON -DFISHPROJ_BUILD_BENCHMARKS=ON -DFISHPROJ_SANITIZE=OFF)
if [ "${1:-}" = "--sanitize" ]; then
  build=build-asan
  # -O1 without debug info: the sanitizers' checks stay whole, and the template-heavy tests
  # compile in half the time of -O2 -g. The examples run (as ctest smoke tests) in build/ only.
  # Warnings are errors in the plain build; here GCC's flow-sensitive warnings
  # (-Wmaybe-uninitialized and the like) see the instrumentation and give false positives.
  args=(-DCMAKE_BUILD_TYPE= "-DCMAKE_CXX_FLAGS=-O1" -DFISHPROJ_WERROR=OFF -DFISHPROJ_SANITIZE=ON
        -DFISHPROJ_BUILD_TESTS=ON
        -DFISHPROJ_BUILD_BENCHMARKS=OFF -DFISHPROJ_BUILD_EXAMPLES=OFF)
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
fi
jobs=$(nproc)
cmake -S . -B "$build" "${args[@]}"
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" -j "$jobs" --output-on-failure --no-tests=error
