#!/usr/bin/env bash
# Installs what fishproj's tests, benchmarks and examples need from Debian's archive
# (the core library itself needs only Eigen). Skips apt when everything is present.
set -euo pipefail
packages=(
  build-essential cmake libeigen3-dev libceres-dev libopencv-dev libopencv-contrib-dev
  libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "fishproj setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
