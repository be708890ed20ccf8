#!/usr/bin/env bash
# Compiles one translation unit per public header of fishproj the way a strict consumer does:
# g++ and clang++, C++17 and C++20, with and without -march=native, all warnings a careful
# project turns on, as errors. Third-party headers (Eigen, Ceres, OpenCV, yaml-cpp, nlohmann)
# are system includes, as CMake makes them for a consumer. Syntax only: the warnings in question
# come from the front end.
#   bash tests/consumer/header_warnings.sh [source dir] [system include dir ...]
# (the system include dirs default to Debian's Eigen and OpenCV; Ceres, glog, yaml-cpp and
# nlohmann are in /usr/include, a system directory already).
set -euo pipefail
src=$(cd "${1:-$(dirname "$0")/../..}" && pwd)
shift || true
system_dirs=("$@")
[ ${#system_dirs[@]} -gt 0 ] || system_dirs=(/usr/include/eigen3 /usr/include/opencv4)
jobs=$(nproc)
compilers=(g++ clang++)
for cxx in "${compilers[@]}"; do
  command -v "$cxx" >/dev/null || { echo "header_warnings: $cxx not found" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

flags=(-fsyntax-only -Werror -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
       -I "$src/include")
for d in "${system_dirs[@]}"; do flags+=(-isystem "$d"); done
# The public headers: everything under include/fishproj but the detail/ folders (those are
# reached through the public headers that include them).
mapfile -t headers < <(cd "$src/include" && find fishproj -name '*.hpp' -not -path '*/detail/*' |
                       sort)
# -march=native changes fishproj's code only where it branches on the target's macros; the
# headers that reach such a branch are compiled both ways, the others (whose code is the same
# either way) without -march, which halves the cost of the check.
mapfile -t target_dependent < <(cd "$src/include" &&
  grep -rlE '^\s*#\s*(if|ifdef|ifndef|elif).*(__AVX|__SSE|__FMA|EIGEN_VECTORIZE|__ARM_NEON|__aarch64__)' fishproj)
jobs_file=$work/jobs
: >"$jobs_file"
native_count=0
for h in "${headers[@]}"; do
  tu=$work/$(echo "$h" | tr '/.' '__').cpp
  printf '#include <%s>\n' "$h" >"$tu"
  archs=("")
  deps=$(g++ -std=c++17 -MM "${flags[@]:1}" "$tu" 2>/dev/null || true)
  for t in "${target_dependent[@]}"; do
    if [[ $deps == *"$t"* ]]; then
      archs+=("-march=native")
      native_count=$((native_count + 1))
      break
    fi
  done
  for cxx in "${compilers[@]}"; do
    for std in c++17 c++20; do
      for arch in "${archs[@]}"; do
        printf '%s\t%s\t%s\t%s\n' "$cxx" "$std" "$arch" "$tu" >>"$jobs_file"
      done
    done
  done
done

# Each compilation prints nothing when clean, else its command and the compiler's output.
printf '%s\n' "${flags[@]}" >"$work/flags"
export work
compile_one() {
  local cxx=$1 std=$2 arch=$3 tu=$4 flags log
  mapfile -t flags <"$work/flags"
  log=$work/$(basename "$tu" .cpp).$cxx.$std${arch:+.native}.log
  # shellcheck disable=SC2086  # $arch is empty or one flag
  if ! "$cxx" -std="$std" $arch "${flags[@]}" "$tu" >"$log" 2>&1 || [ -s "$log" ]; then
    echo "FAIL: $cxx -std=$std $arch $(head -1 "$tu")"
    cat "$log"
  fi
}
export -f compile_one
failures=$(tr '\t' '\n' <"$jobs_file" | xargs -d '\n' -n 4 -P "$jobs" bash -c 'compile_one "$@"' _)
if [ -n "$failures" ]; then
  echo "$failures"
  exit 1
fi
echo "header_warnings: ${#headers[@]} headers (${native_count} of them also with -march=native)" \
     "x ${#compilers[@]} compilers x 2 standards, $(wc -l <"$jobs_file") compilations, warning-free"
