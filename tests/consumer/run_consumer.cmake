# Runs one consumer test (MODE = find_package or add_subdirectory): installs fishproj into a
# private prefix where needed, then configures, builds and runs the consumer project.
cmake_minimum_required(VERSION 3.16)
set(root ${CONSUMER_BINARY_ROOT}/${MODE})
file(REMOVE_RECURSE ${root})
file(MAKE_DIRECTORY ${root})

function(run_step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

set(consumer_args -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCMAKE_BUILD_TYPE=Release)
if(MODE STREQUAL "find_package")
  # Install the package as a user would: a top-level configure with only the install on.
  run_step(${CMAKE_COMMAND} -S ${FISHPROJ_SOURCE_DIR} -B ${root}/fishproj-build
           -G ${CMAKE_GENERATOR} -DFISHPROJ_BUILD_TESTS=OFF -DFISHPROJ_BUILD_BENCHMARKS=OFF
           -DFISHPROJ_BUILD_EXAMPLES=OFF -DFISHPROJ_BUILD_PYTHON=OFF
           -DCMAKE_INSTALL_PREFIX=${root}/prefix)
  run_step(${CMAKE_COMMAND} --install ${root}/fishproj-build)
  list(APPEND consumer_args -DCMAKE_PREFIX_PATH=${root}/prefix)
else()
  list(APPEND consumer_args -DFISHPROJ_SOURCE_DIR=${FISHPROJ_SOURCE_DIR})
endif()
# LINKS (find_package only): the consumer also builds and runs consumer_links, a translation
# unit per camera header alone (links/links.cmake).
if(LINKS)
  list(APPEND consumer_args -DCONSUMER_LINKS=ON)
endif()
run_step(${CMAKE_COMMAND} -S ${CMAKE_CURRENT_LIST_DIR}/${MODE} -B ${root}/app-build
         -G ${CMAKE_GENERATOR} ${consumer_args})
cmake_host_system_information(RESULT cores QUERY NUMBER_OF_LOGICAL_CORES)
run_step(${CMAKE_COMMAND} --build ${root}/app-build --parallel ${cores})
run_step(${root}/app-build/consumer_app)
if(LINKS)
  run_step(${root}/app-build/consumer_links)
endif()
message(STATUS "consumer (${MODE}) built and ran")
