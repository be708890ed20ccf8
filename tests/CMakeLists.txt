# fishproj's tests: every tests/test_*.cpp is one GoogleTest executable, linked against the
# core and every optional layer (the tests exercise them all).
find_package(GTest REQUIRED)
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco
             OPTIONAL_COMPONENTS ccalib)
include(GoogleTest)

# FISHPROJ_TEST_FILTER: a regular expression on the executables' names to build only some
# (scripts/test.sh --native builds the SIMD paths' tests alone); empty builds them all.
set(FISHPROJ_TEST_FILTER "" CACHE STRING "Build only the test executables whose name matches")
file(GLOB FISHPROJ_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS FISHPROJ_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  if(FISHPROJ_TEST_FILTER AND NOT name MATCHES "${FISHPROJ_TEST_FILTER}")
    continue()
  endif()
  # The BlazePose tests are not in the sanitizer build: their time goes to OpenCV DNN, which is
  # not instrumented, the fishproj code they run (estimate_person, the warps, the solve) is
  # checked there by test_pipeline and test_warp, and they would add the build's longest
  # compilation (6.5 CPU minutes under ASan) to CI.
  if(FISHPROJ_SANITIZE AND name STREQUAL "test_pipeline_blazepose")
    continue()
  endif()
  # The XNNPACK runtime's test, where the build has the runtime (cmake/FishprojXnnpack.cmake).
  if(name STREQUAL "test_xnnpack" AND NOT FISHPROJ_HAVE_XNNPACK_RUNTIME)
    continue()
  endif()
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                             ${PROJECT_SOURCE_DIR}/examples/common)
  target_include_directories(${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(${name} PRIVATE fishproj::fishproj fishproj_dev_flags GTest::gtest_main
                                        Ceres::ceres ${OpenCV_LIBS})
  if(TARGET fishproj::io)
    target_link_libraries(${name} PRIVATE fishproj::io)
  endif()
  if(OpenCV_ccalib_FOUND)  # cv::omnidir, from opencv-contrib
    target_compile_definitions(${name} PRIVATE FISHPROJ_HAVE_CV_OMNIDIR=1)
  endif()
  target_compile_definitions(${name} PRIVATE
    FISHPROJ_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    FISHPROJ_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/output)
# The chessboard photos of Debian's opencv-doc (installed by scripts/setup.sh) for test_corners,
# which fails naming the folder where they are missing.
set(FISHPROJ_OPENCV_SAMPLES_DIR /usr/share/doc/opencv-doc/examples/data CACHE PATH
    "OpenCV's sample data (left01.jpg ... left14.jpg)")
if(TARGET test_corners)
  target_compile_definitions(test_corners PRIVATE
    FISHPROJ_OPENCV_SAMPLES_DIR="${FISHPROJ_OPENCV_SAMPLES_DIR}")
endif()
# The target files of examples/data/targets, which the README names.
if(TARGET test_targets)
  target_compile_definitions(test_targets PRIVATE FISHPROJ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

if(NOT FISHPROJ_TEST_FILTER)
# Consumer tests: a project that uses an installed fishproj through find_package, and one that
# pulls the source tree in with add_subdirectory. Each configures, builds and runs a tiny app.
set(_consumer_common
  -DFISHPROJ_SOURCE_DIR=${PROJECT_SOURCE_DIR}
  -DCONSUMER_BINARY_ROOT=${CMAKE_CURRENT_BINARY_DIR}/consumer
  -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
  -DCMAKE_GENERATOR=${CMAKE_GENERATOR})
# The find_package consumer also links every camera header alone (consumer/links/), in the
# plain build only: the sanitizer pass would compile the same program again with clang, and it
# checks what the headers include, not the compiler.
if(FISHPROJ_SANITIZE)
  set(_consumer_links OFF)
else()
  set(_consumer_links ON)
endif()
add_test(NAME consumer.find_package
  COMMAND ${CMAKE_COMMAND} ${_consumer_common} -DMODE=find_package -DLINKS=${_consumer_links}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
add_test(NAME consumer.add_subdirectory
  COMMAND ${CMAKE_COMMAND} ${_consumer_common} -DMODE=add_subdirectory
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer.find_package consumer.add_subdirectory PROPERTIES TIMEOUT 600)
endif()

# Every public header alone in a translation unit, compiled (syntax only) by g++ and clang++,
# C++17 and C++20, with and without -march=native, with -Wall -Wextra -Wpedantic -Wshadow
# -Wconversion -Wsign-conversion -Werror. Off by default (about 3 minutes of both cores);
# scripts/test.sh turns it on.
option(FISHPROJ_HEADER_CHECK "Test every public header alone under a strict consumer's warnings"
       OFF)
if(FISHPROJ_HEADER_CHECK)
  get_target_property(_eigen_dirs Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  add_test(NAME consumer.header_warnings
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/header_warnings.sh ${PROJECT_SOURCE_DIR}
            ${_eigen_dirs} ${OpenCV_INCLUDE_DIRS})
  set_tests_properties(consumer.header_warnings PROPERTIES TIMEOUT 1200)
endif()

# The model converter's tests (tools/, Python): the converted BlazePose models against the
# numpy reference and OpenCV DNN, and the converter on small generated models. They need the
# models of scripts/setup_models.sh (and fail naming it where they are missing). Not in the
# sanitizer build: they load no code compiled here, so ASan/UBSan would check nothing.
if(NOT FISHPROJ_SANITIZE AND NOT FISHPROJ_TEST_FILTER)
  add_test(NAME python.converter
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.converter PROPERTIES TIMEOUT 600
    ENVIRONMENT "FISHPROJ_MODELS_DIR=${PROJECT_SOURCE_DIR}/models;PYTHONDONTWRITEBYTECODE=1")
endif()

# The pipeline with BlazePose: the models of scripts/setup_models.sh and OpenCV DNN (and the
# person detector of examples/common, whose header has HOG's objdetect).
if(TARGET test_pipeline_blazepose)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn objdetect)
  target_link_libraries(test_pipeline_blazepose PRIVATE ${OpenCV_LIBS})
  target_compile_definitions(test_pipeline_blazepose PRIVATE
    FISHPROJ_MODEL_DIR="${PROJECT_SOURCE_DIR}/models" FISHPROJ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The person detectors of examples/common/detector.hpp: OpenCV's HOG is in objdetect.
if(TARGET test_detect)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc objdetect dnn)
  target_link_libraries(test_detect PRIVATE ${OpenCV_LIBS})
endif()

# The frame streams of examples/common/stream.hpp: oneTBB, and OpenCV's videoio for the videos.
if(TARGET test_stream)
  find_package(TBB REQUIRED)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs objdetect videoio dnn)
  target_link_libraries(test_stream PRIVATE TBB::tbb ${OpenCV_LIBS})
  target_compile_definitions(test_stream PRIVATE
    FISHPROJ_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

# The BlazePose person detector (models/blazepose_detector.onnx of scripts/setup_models.sh) and
# the user-given ONNX detector, on tiny YOLO-style models written at build time by
# tests/python/make_tiny_detector.py: YOLOv5's layout, YOLOv8's and a square output
# (tiny_detector_v5.onnx, _v8, _square; fishproj_pose's ctests use them too).
if(TARGET test_detect_blazepose)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc objdetect dnn)
  target_link_libraries(test_detect_blazepose PRIVATE ${OpenCV_LIBS})
  set(_tiny_detectors)
  foreach(layout v5 v8 square)
    set(_tiny ${CMAKE_CURRENT_BINARY_DIR}/tiny_detector_${layout}.onnx)
    add_custom_command(OUTPUT ${_tiny}
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/make_tiny_detector.py
              ${_tiny} --layout ${layout}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/make_tiny_detector.py
      COMMENT "Writing the tiny ONNX detector ${layout} of test_detect_blazepose")
    list(APPEND _tiny_detectors ${_tiny})
  endforeach()
  add_custom_target(test_detect_blazepose_model ALL DEPENDS ${_tiny_detectors})
  add_dependencies(test_detect_blazepose test_detect_blazepose_model)
  target_compile_definitions(test_detect_blazepose PRIVATE
    FISHPROJ_MODEL_DIR="${PROJECT_SOURCE_DIR}/models"
    FISHPROJ_TINY_DETECTOR="${CMAKE_CURRENT_BINARY_DIR}/tiny_detector_v5.onnx"
    FISHPROJ_TINY_DETECTOR_V8="${CMAKE_CURRENT_BINARY_DIR}/tiny_detector_v8.onnx"
    FISHPROJ_TINY_DETECTOR_SQUARE="${CMAKE_CURRENT_BINARY_DIR}/tiny_detector_square.onnx")
endif()

# The XNNPACK runtime against OpenCV DNN: small graphs written with ONNX's protobuf classes, and
# the BlazePose models of scripts/setup_models.sh.
if(TARGET test_xnnpack)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
  target_link_libraries(test_xnnpack PRIVATE fishproj_xnnpack onnx_proto ${Protobuf_LIBRARIES}
                        ${OpenCV_LIBS})
  target_compile_definitions(test_xnnpack PRIVATE
    FISHPROJ_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
endif()
