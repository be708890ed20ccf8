# One benchmark binary, fishproj_benchmarks, from every benchmarks/bench_*.cpp. It is built for
# the machine it runs on (-O3 -march=native on this target only, never on fishproj itself).
find_package(benchmark REQUIRED)
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d dnn objdetect)
find_package(OpenCV QUIET COMPONENTS ccalib)

file(GLOB FISHPROJ_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(fishproj_benchmarks ${FISHPROJ_BENCH_SOURCES})
target_include_directories(fishproj_benchmarks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/examples/common)
target_include_directories(fishproj_benchmarks SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(fishproj_benchmarks PRIVATE fishproj::fishproj fishproj_dev_flags
                      benchmark::benchmark benchmark::benchmark_main Ceres::ceres ${OpenCV_LIBS}
                      fishproj_xnnpack)
target_compile_options(fishproj_benchmarks PRIVATE -O3 -march=native)
# GCC 12 reports Eigen's AVX-512 code inlined here (the calibration benchmarks' matrix-vector
# products) inside its own avx512fintrin.h: `__m256d __Y = __Y;`, the _mm512_undefined_*
# placeholder, as maybe-uninitialized (hundreds of times), a known false positive of GCC
# 12.0-12.2, as for the native Python module.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(fishproj_benchmarks PRIVATE -Wno-maybe-uninitialized)
endif()
# bench_pipeline.cpp, bench_detect.cpp: the converted BlazePose models of scripts/setup_models.sh.
target_compile_definitions(fishproj_benchmarks PRIVATE
                           FISHPROJ_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
