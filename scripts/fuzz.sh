#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang, ASan + UBSan) in build-fuzz/ and runs each a bounded
# number of inputs from its committed seed corpus (fuzz/corpus/<harness>/). Fails on any crash,
# sanitizer report or contract violation; the input that broke it is left in
# build-fuzz/artifacts/ (rerun it with: build-fuzz/fuzz/<harness> <file>).
#   bash scripts/fuzz.sh                 # CI: a fixed seed and input count per harness, the
#                                        # same inputs every run (about 30 s each; 2-3 min with
#                                        # the build)
#   bash scripts/fuzz.sh --seconds 600   # longer runs, on demand, random seeds
#   bash scripts/fuzz.sh --seconds 600 fuzz_models fuzz_models_native
#                                        # before merging a change to a camera model or a batch
#                                        # kernel: 10 minutes per model harness
# Harnesses: fuzz_readers and fuzz_models by default; fuzz_models_native (the models built with
# -march=native: the AVX2 / AVX-512 batch kernels) on demand. With --seconds, inputs that reach
# new code are kept in build-fuzz/corpus/<name>/ (not committed) and seed the next such run.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=""
harnesses=()
while (($#)); do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
((${#harnesses[@]})) || harnesses=(fuzz_readers fuzz_models)
bash scripts/setup.sh
build=build-fuzz
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE= -DFISHPROJ_WERROR=ON \
  -DFISHPROJ_BUILD_FUZZERS=ON -DFISHPROJ_BUILD_TESTS=OFF -DFISHPROJ_BUILD_BENCHMARKS=OFF \
  -DFISHPROJ_BUILD_EXAMPLES=OFF -DFISHPROJ_INSTALL=OFF >/dev/null
cmake --build "$build" -j "$(nproc)" --target "${harnesses[@]}"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p "$build/artifacts"
for h in "${harnesses[@]}"; do
  name=${h#fuzz_}
  name=${name%_native}  # the -march=native build shares the corpus of its source
  mkdir -p "$build/corpus/$name"
  # CI: the inputs of a fixed seed, as many as an idle core runs in about 30 s (a test that
  # fails then fails every time, on every machine); on demand: a time limit, a random seed.
  case "$name" in
    readers) runs=40000 ;;
    *) runs=12000 ;;
  esac
  limit=(-seed=1 -runs="$runs")
  [ -z "$seconds" ] || limit=(-max_total_time="$seconds")
  echo "== $h: ${limit[*]}"
  # New inputs go to the first corpus folder (the scratch one); the seeds are only read.
  # -timeout: an input that takes seconds is a hang (the slowest seeds take milliseconds).
  log="$build/$h.log"
  # The fixed-seed run starts from the seeds alone, so that it does not depend on earlier runs.
  corpus="$build/corpus/$name"
  [ -n "$seconds" ] || { corpus="$build/corpus-ci/$h"; rm -rf "$corpus"; mkdir -p "$corpus"; }
  if ! "$build/fuzz/$h" "$corpus" "fuzz/corpus/$name" "${limit[@]}" \
      -timeout=10 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 \
      -artifact_prefix="$build/artifacts/$h-" >"$log" 2>&1; then
    tail -n 80 "$log" >&2
    echo "$h failed; the input is in $build/artifacts/, the whole log in $log" >&2
    exit 1
  fi
  grep -E '^(Done|stat::number_of_executed_units|stat::new_units_added)' "$log" || true
done
echo "fuzzing finished: ${harnesses[*]}, clean"
