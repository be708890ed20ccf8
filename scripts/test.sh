#!/usr/bin/env bash
# Sets up, builds fishproj (warnings as errors) and runs the whole test suite.
#   bash scripts/test.sh             # build/ , Release
#   bash scripts/test.sh --sanitize  # build-asan/ , AddressSanitizer + UndefinedBehaviorSanitizer
#   bash scripts/test.sh --clang     # build-clang/ , clang++ with -march=native, Release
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
elif [ "${1:-}" = "--clang" ]; then
  # The other compiler, and the AVX2 / AVX-512 batch kernels and samplers that -march=native
  # builds get (the plain build compiles for baseline x86-64). Warnings are errors here too. No
  # benchmarks or examples: they add build time and no test beyond the plain build's.
  build=build-clang
  # Also the test of every public header alone with both compilers under a strict consumer's
  # warnings (tests/consumer/header_warnings.sh).
  # -ffp-contract=off: with FMA, clang fuses a * b + c in the scalar models but not across the
  # batch kernels' packet operations, and the two then differ by more than the tests allow (DS
  # unprojection Jacobians near the image rim, a KB4 validity flag); without contraction both
  # round the same operations, as on baseline x86-64.
  args=(-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release
        "-DCMAKE_CXX_FLAGS=-march=native -ffp-contract=off"
        -DFISHPROJ_WERROR=ON -DFISHPROJ_BUILD_TESTS=ON -DFISHPROJ_BUILD_EXAMPLES=OFF
        -DFISHPROJ_BUILD_BENCHMARKS=OFF -DFISHPROJ_SANITIZE=OFF -DFISHPROJ_HEADER_CHECK=ON)
fi
jobs=$(nproc)
cmake -S . -B "$build" "${args[@]}"
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" -j "$jobs" --output-on-failure --no-tests=error
