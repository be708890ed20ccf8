#!/usr/bin/env bash
# Sets up, builds fishproj's examples and runs the main job on its embedded defaults: the people
# found by BlazePose's person detector through the panorama of the lens and their absolute 3D
# poses with BlazePose, on the two sample fisheye images (made from opencv-doc's photos with the
# committed cameras of examples/data/sample/): the level one (basketball1.png, --tilt 0):
# out/poses.json and the overlay picture out/overlay.png; the ceiling one (basketball2.png seen by
# a lens looking straight down, --tilt 90): out/poses_ceiling.json and out/overlay_ceiling.png.
# Then the sample stream (40 frames of opencv-doc's vtest.avi re-rendered into the
# lens looking 20 degrees down; its people, small and seen from above, are found by OpenCV's HOG
# detector through a panorama), on all cores: out/stream.jsonl (a JSON line per frame) and the
# overlay video out/stream_overlay.mp4. Then the synthetic projection study (table on the terminal,
# out/study.json, figures in out/plots/) and the five-model person crops of the embedded scene
# (out/crops.png).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup_models.sh
cmake -S . -B build -DCMAKE_CXX_COMPILER=g++ -DCMAKE_BUILD_TYPE=Release -DFISHPROJ_BUILD_TESTS=OFF \
  -DFISHPROJ_BUILD_BENCHMARKS=OFF
cmake --build build -j "$(nproc)" --target fishproj_make_sample fishproj_pose fishproj_study \
  fishproj_crops fishproj_fov
mkdir -p out
./build/examples/fishproj_make_sample --out out/sample
./build/examples/fishproj_pose --image out/sample/basketball_ds.png \
  --camera examples/data/sample/camera.json --detect blazepose --tilt 0 \
  --out out/poses.json --overlay out/overlay.png --verbose
./build/examples/fishproj_pose --image out/sample/ceiling_ds.png \
  --camera examples/data/sample/ceiling_camera.json --detect blazepose --tilt 90 \
  --out out/poses_ceiling.json --overlay out/overlay_ceiling.png --verbose
./build/examples/fishproj_make_sample --video out/sample/vtest_ds.avi --frames 40
./build/examples/fishproj_pose --video out/sample/vtest_ds.avi \
  --camera examples/data/sample/camera.json --detect hog --tilt 20 \
  --out out/stream.jsonl --overlay-video out/stream_overlay.mp4
./build/examples/fishproj_fov
./build/examples/fishproj_crops --out out/crops.png
./build/examples/fishproj_study --json out/study.json "$@"
# The study's figures, drawn with matplotlib from its JSON.
/usr/bin/python3 examples/python/plots.py out/study.json out/plots
