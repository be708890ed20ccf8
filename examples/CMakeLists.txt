# Example programs: every examples/*.cpp becomes fishproj_<name>. They may use OpenCV, Ceres,
# CLI11 and the io layer.
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d dnn)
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
  # The converted BlazePose models (scripts/setup_models.sh).
  target_compile_definitions(fishproj_${name} PRIVATE
                             FISHPROJ_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
endforeach()

# Each example runs once on its embedded default input under ctest.
if(FISHPROJ_BUILD_TESTS)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/smoke)
  file(MAKE_DIRECTORY ${_out})
  set(_smoke_fov fishproj_fov)
  set(_smoke_crops fishproj_crops --out ${_out}/crops.png)
  set(_smoke_study fishproj_study --scenes 300 --json ${_out}/study.json)
  set(_smoke_convert fishproj_convert --from ${PROJECT_SOURCE_DIR}/tests/data/io/opencv_fisheye.yaml
                     --to-model ds --out ${_out}/converted.json)
  set(_smoke_calibrate fishproj_calibrate --out ${_out}/calibration.json
                       --report ${_out}/calibration_report.png)
  # The sample fisheye image, made from opencv-doc's photo.
  set(_smoke_make_sample fishproj_make_sample --out ${_out}/sample)
  foreach(src IN LISTS FISHPROJ_EXAMPLE_SOURCES)
    get_filename_component(name ${src} NAME_WE)
    if(DEFINED _smoke_${name})
      add_test(NAME example.${name} COMMAND ${_smoke_${name}})
      set_tests_properties(example.${name} PROPERTIES TIMEOUT 600)
    endif()
  endforeach()
endif()
