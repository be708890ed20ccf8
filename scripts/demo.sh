#!/usr/bin/env bash
# Sets up, builds fishproj's examples and runs the main job on its embedded default: the
# synthetic projection study (table on the terminal, out/study.json, figures in out/plots/) and
# the five-model person crops of the embedded scene (out/crops.png).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup_models.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DFISHPROJ_BUILD_TESTS=OFF \
  -DFISHPROJ_BUILD_BENCHMARKS=OFF
cmake --build build -j "$(nproc)" --target fishproj_study fishproj_crops fishproj_fov
mkdir -p out
./build/examples/fishproj_fov
./build/examples/fishproj_crops --out out/crops.png
./build/examples/fishproj_study --json out/study.json "$@"
# The study's figures, drawn with matplotlib from its JSON.
/usr/bin/python3 examples/python/plots.py out/study.json out/plots
