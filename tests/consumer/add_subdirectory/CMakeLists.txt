cmake_minimum_required(VERSION 3.16)
project(fishproj_add_subdirectory_consumer LANGUAGES CXX)
add_subdirectory(${FISHPROJ_SOURCE_DIR} fishproj)
# fishproj is not the top-level project here: its tests, benchmarks and examples stay off.
if(TARGET fishproj_dev_flags AND FISHPROJ_BUILD_TESTS)
  message(FATAL_ERROR "fishproj's tests must default to OFF under add_subdirectory")
endif()
add_executable(consumer_app ../consumer_app.cpp)
target_link_libraries(consumer_app PRIVATE fishproj::fishproj)
