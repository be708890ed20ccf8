#!/usr/bin/env bash
# Sets up, builds fishproj's examples and runs the main example on its embedded default input.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DFISHPROJ_BUILD_TESTS=OFF
cmake --build build -j "$(nproc)" --target fishproj_fov
./build/examples/fishproj_fov "$@"
