# Example programs: every examples/*.cpp becomes fishproj_<name>. They may use OpenCV, Ceres,
# CLI11 and the io layer.
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(CLI11 REQUIRED)

file(GLOB FISHPROJ_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS FISHPROJ_EXAMPLE_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(fishproj_${name} ${src})
  target_include_directories(fishproj_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
  target_include_directories(fishproj_${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(fishproj_${name} PRIVATE fishproj::fishproj fishproj_dev_flags
                        Ceres::ceres ${OpenCV_LIBS} CLI11::CLI11)
  if(TARGET fishproj::io)
    target_link_libraries(fishproj_${name} PRIVATE fishproj::io)
  endif()
endforeach()
