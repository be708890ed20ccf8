# libFuzzer harnesses (clang only), built with AddressSanitizer + UndefinedBehaviorSanitizer:
# every reader (fuzz_readers) and every model's scalar and batch functions (fuzz_models).
# Seed corpora are under corpus/<harness>/; scripts/fuzz.sh builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FISHPROJ_BUILD_FUZZERS needs clang (libFuzzer); configure with "
                      "-DCMAKE_CXX_COMPILER=clang++")
endif()
if(NOT TARGET fishproj::io)
  message(FATAL_ERROR "FISHPROJ_BUILD_FUZZERS needs yaml-cpp and nlohmann_json (fishproj::io)")
endif()

# fuzz_models_native: the same harness built for the machine it runs on (-march=native), so that
# the batch functions run the widest SIMD kernels there are (AVX2, AVX-512) rather than SSE2.
foreach(name fuzz_readers fuzz_models fuzz_models_native)
  string(REPLACE "_native" "" source ${name})
  add_executable(${name} ${source}.cpp)
  target_link_libraries(${name} PRIVATE fishproj::fishproj fishproj::io fishproj_dev_flags)
  # -O1 with line tables: the sanitizers' checks whole, readable stack traces, quick builds.
  target_compile_options(${name} PRIVATE -O1 -gline-tables-only -fno-omit-frame-pointer
                         -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# No contraction into FMAs: scalar and batch code then round alike and the flags must agree
# exactly (with contraction, batch.hpp allows the other flag within an ulp of a boundary).
target_compile_options(fuzz_models_native PRIVATE -march=native -ffp-contract=off)
