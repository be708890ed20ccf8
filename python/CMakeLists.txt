# The Python module `fishproj` (pybind11). Built where pybind11, Ceres (fishproj::calib) and the
# file formats (fishproj::io) are found; the interpreter is Python3_EXECUTABLE, by default
# /usr/bin/python3 where it exists (Debian's, which has pybind11, numpy and pytest).
if(NOT DEFINED PYTHON_EXECUTABLE AND NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the module")
endif()
if(DEFINED Python3_EXECUTABLE AND NOT DEFINED PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE FILEPATH "Python interpreter of the module")
endif()
if(NOT TARGET pybind11::module)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT pybind11_FOUND AND NOT TARGET pybind11::module)
  message(STATUS "fishproj: pybind11 not found, the Python module is not built")
  return()
endif()
if(NOT TARGET fishproj_calib OR NOT TARGET fishproj_io)
  message(STATUS "fishproj: the Python module needs Ceres, yaml-cpp and nlohmann-json; not built")
  return()
endif()

# -march=native compiles the module for the machine it is built on (its SIMD kernels then use
# AVX2 / AVX-512 where that CPU has them); off by default: a portable module, and the native build
# of these files takes far longer and more memory.
option(FISHPROJ_PYTHON_NATIVE "Compile the Python module with -march=native" OFF)

# NO_EXTRAS: no link-time optimisation (its serial link of these files took over ten minutes
# here); the symbols stay hidden all the same.
pybind11_add_module(fishproj_python MODULE NO_EXTRAS
  src/module.cpp src/cameras.cpp src/crops.cpp src/pose.cpp src/calib.cpp src/pipeline.cpp
  src/xnnpack.cpp)
set_target_properties(fishproj_python PROPERTIES
  OUTPUT_NAME fishproj
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# fishproj.XnnpackModel: the examples' XNNPACK runtime (cmake/FishprojXnnpack.cmake; where it is
# absent the class is there and raises why).
target_link_libraries(fishproj_python PRIVATE fishproj::fishproj fishproj::calib fishproj::io
                      fishproj_dev_flags fishproj_xnnpack)
target_compile_definitions(fishproj_python PRIVATE FISHPROJ_VERSION="${PROJECT_VERSION}")
if(FISHPROJ_PYTHON_NATIVE)
  # GCC 12 reports Eigen's AVX-512 code inlined here inside its own avx512fintrin.h: the
  # _mm512_undefined_* placeholders as maybe-uninitialized, and the masked loads of 3-vectors as
  # array-bounds violations (false positives of the intrinsics' wrappers).
  target_compile_options(fishproj_python PRIVATE -march=native -Wno-maybe-uninitialized
                         -Wno-array-bounds)
endif()
# The stub next to the module, so that editors find it in the build tree too.
configure_file(fishproj.pyi ${CMAKE_CURRENT_BINARY_DIR}/fishproj.pyi COPYONLY)

# Installed into the interpreter's site-packages under the install prefix (Debian's python reads
# <prefix>/lib/python3.X/dist-packages for /usr/local).
if(NOT DEFINED FISHPROJ_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${PYTHON_EXECUTABLE} -c
      "import sysconfig, sys; v = '%d.%d' % sys.version_info[:2]; print('lib/python' + v + ('/dist-packages' if sysconfig.get_default_scheme() == 'posix_local' else '/site-packages'))"
    OUTPUT_VARIABLE _fishproj_py_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(FISHPROJ_PYTHON_INSTALL_DIR ${_fishproj_py_dir} CACHE STRING
      "Where cmake --install puts the Python module, relative to the prefix")
endif()
install(TARGETS fishproj_python LIBRARY DESTINATION ${FISHPROJ_PYTHON_INSTALL_DIR})
install(FILES fishproj.pyi DESTINATION ${FISHPROJ_PYTHON_INSTALL_DIR})

if(FISHPROJ_BUILD_TESTS)
  # pytest exits non-zero (5) when it collects nothing, so an empty run fails here too;
  # conftest.py also fails the run when a test file is not collected.
  add_test(NAME python.pytest
    COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set(_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "FISHPROJ_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
           "FISHPROJ_BINARY_DIR=${PROJECT_BINARY_DIR}")
  # The BlazePose example's test makes the sample with fishproj_make_sample and compares its
  # people with fishproj_pose's (where the examples are built).
  foreach(_program make_sample pose)
    if(TARGET fishproj_${_program})
      string(TOUPPER ${_program} _name)
      list(APPEND _env "FISHPROJ_${_name}=$<TARGET_FILE:fishproj_${_program}>")
    endif()
  endforeach()
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 600 ENVIRONMENT "${_env}")
endif()
