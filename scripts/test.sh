#!/usr/bin/env bash
# Sets up, builds fishproj (warnings as errors) and runs the whole test suite.
#   bash scripts/test.sh             # build/ : g++, Release, every test, the Python module and its
#                                    # pytest tests, and every public header alone under a strict
#                                    # consumer's warnings (g++ and clang++)
#   bash scripts/test.sh --sanitize  # build-asan/ : clang++, AddressSanitizer +
#                                    # UndefinedBehaviorSanitizer, every test
#   bash scripts/test.sh --native    # build-native/ : g++ -march=native, the tests of the batch
#                                    # kernels, the warps and the samplers (AVX2 / AVX-512)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup_models.sh
build=build
# Every option set here explicitly: build/ may hold a cache from scripts/demo.sh, which turns the
# tests off.
common=(-DFISHPROJ_WERROR=ON -DFISHPROJ_BUILD_TESTS=ON -DFISHPROJ_TEST_FILTER=)
args=(-DCMAKE_CXX_COMPILER=g++ -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=
      -DFISHPROJ_BUILD_EXAMPLES=ON -DFISHPROJ_BUILD_BENCHMARKS=ON -DFISHPROJ_SANITIZE=OFF
      -DFISHPROJ_HEADER_CHECK=ON -DFISHPROJ_BUILD_PYTHON=ON)
case "${1:-}" in
  "") ;;
  --sanitize)
    # The other compiler: the sanitizer pass is also the clang++ build of the tests. -O1 without
    # debug info: the sanitizers' checks stay whole, and the template-heavy tests compile in half
    # the time of -O2 -g. The examples run (as ctest smoke tests) in build/ only.
    build=build-asan
    args=(-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE= "-DCMAKE_CXX_FLAGS=-O1"
          -DFISHPROJ_SANITIZE=ON -DFISHPROJ_BUILD_BENCHMARKS=OFF -DFISHPROJ_BUILD_EXAMPLES=OFF
          -DFISHPROJ_HEADER_CHECK=OFF -DFISHPROJ_BUILD_PYTHON=OFF)
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    ;;
  --native)
    # The AVX2 / AVX-512 batch kernels and samplers that -march=native builds get (the other
    # builds compile for baseline x86-64), in the tests that exercise them: each compares the
    # SIMD path with the portable one and with the scalar models. Only those tests: the others
    # run the same code either way, and the prebuilt Ceres they link was built for baseline
    # x86-64 (Eigen's alignment then differs across the library boundary).
    # -ffp-contract=off: with FMA the compiler fuses a * b + c in the scalar models but not
    # across the batch kernels' packet operations, and the two then differ by more than the
    # tests allow (DS unprojection Jacobians near the image rim, a KB4 validity flag); without
    # contraction both round the same operations, as on baseline x86-64.
    # -Wno-error=maybe-uninitialized: GCC 12 warns inside its own AVX-512 intrinsics header
    # (avx512fintrin.h: `__m512 __Y = __Y;`, a known false positive of GCC 12.0-12.2) wherever
    # Eigen's AVX-512 sqrt is inlined; the warning is still printed.
    build=build-native
    args=(-DCMAKE_CXX_COMPILER=g++ -DCMAKE_BUILD_TYPE=Release
          "-DCMAKE_CXX_FLAGS=-march=native -ffp-contract=off -Wno-error=maybe-uninitialized"
          "-DFISHPROJ_TEST_FILTER=^test_(batch|warp|warp_opencv|camera_extreme)$"
          -DFISHPROJ_BUILD_EXAMPLES=OFF -DFISHPROJ_BUILD_BENCHMARKS=OFF -DFISHPROJ_SANITIZE=OFF
          -DFISHPROJ_HEADER_CHECK=OFF -DFISHPROJ_BUILD_PYTHON=OFF)
    ;;
  *) echo "usage: bash scripts/test.sh [--sanitize | --native]" >&2; exit 2 ;;
esac
jobs=$(nproc)
cmake -S . -B "$build" "${common[@]}" "${args[@]}"
# A cache made with another compiler (scripts/demo.sh's default c++, say) is deleted by CMake when
# the compiler changes, and the options given here are then lost with it: check that they hold,
# and configure from an empty cache when they do not.
if ! grep -q '^FISHPROJ_WERROR:BOOL=ON$' "$build/CMakeCache.txt"; then
  rm -rf "$build/CMakeCache.txt" "$build/CMakeFiles"
  cmake -S . -B "$build" "${common[@]}" "${args[@]}"
fi
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" -j "$jobs" --output-on-failure --no-tests=error
