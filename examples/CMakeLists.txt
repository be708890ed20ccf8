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
  # The sample is made from opencv-doc's photo, then the pipeline runs on it.
  set(_smoke_make_sample fishproj_make_sample --out ${_out}/sample)
  set(_smoke_pose fishproj_pose --image ${_out}/sample/basketball_ds.png
                  --camera ${PROJECT_SOURCE_DIR}/examples/data/sample/camera.json
                  --boxes ${PROJECT_SOURCE_DIR}/examples/data/sample/boxes.json
                  --out ${_out}/poses.json --overlay ${_out}/overlay.png --verbose)
  foreach(src IN LISTS FISHPROJ_EXAMPLE_SOURCES)
    get_filename_component(name ${src} NAME_WE)
    if(DEFINED _smoke_${name})
      add_test(NAME example.${name} COMMAND ${_smoke_${name}})
      set_tests_properties(example.${name} PROPERTIES TIMEOUT 600)
    endif()
  endforeach()
  set_tests_properties(example.pose PROPERTIES DEPENDS example.make_sample)

  # fishproj_convert on an Intel RealSense T265's KB4 calibration (basalt's; a lens of about 165
  # deg whose image corners lie beyond it): over the whole image the DS fit warns, naming the
  # band where it fails, the models that fit better and the polynomial's growth; within the lens
  # `best` picks EUCM, at 0.2-0.3 px.
  set(_t265 ${PROJECT_SOURCE_DIR}/tests/data/io/basalt_t265_kb4.json)
  add_test(NAME example.convert.warns
           COMMAND sh -c "out=$(\"$0\" \"$@\" 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 0 ] && echo \"$out\" | grep -q 'warning: .*does not reproduce the source' && echo \"$out\" | grep -q 'warning: .*polynomial model' && echo \"$out\" | grep -q 'models that fit better over these rays: '"
                   $<TARGET_FILE:fishproj_convert> --from ${_t265} --to-model ds
                   --out ${_out}/t265_ds.json --report ${_out}/t265_ds_report.json)
  add_test(NAME example.convert.best
           COMMAND fishproj_convert --from ${_t265} --to-model best --max-angle 82
                   --out ${_out}/t265_best.json --report ${_out}/t265_best_report.json)
  set_tests_properties(example.convert.best PROPERTIES
                       PASS_REGULAR_EXPRESSION "eucm +4163 +0\\.2[0-9]+ .*<- best")

  # fishproj_pose on bad input: exit status 1 and a message that says what is wrong.
  set(_sample ${PROJECT_SOURCE_DIR}/examples/data/sample)
  set(_pose_args --image ${_out}/sample/basketball_ds.png --camera ${_sample}/camera.json
                 --boxes ${_sample}/boxes.json --out ${_out}/poses_bad.json)
  function(fishproj_pose_fails name regex)
    add_test(NAME example.pose.${name}
             COMMAND sh -c "out=$(\"$0\" \"$@\" 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q -e '${regex}'"
                     $<TARGET_FILE:fishproj_pose> ${_pose_args} ${ARGN})
    set_tests_properties(example.pose.${name} PROPERTIES DEPENDS example.make_sample)
  endfunction()
  fishproj_pose_fails(bad_image "cannot read image" --image ${_sample}/boxes.json)
  fishproj_pose_fails(image_size "the image is 640x480, the camera 1920x1200"
                      --image /usr/share/doc/opencv-doc/examples/data/basketball1.png)
  fishproj_pose_fails(bad_camera "not a calibration" --camera ${_sample}/bad/camera_unreadable.yaml)
  fishproj_pose_fails(bad_boxes "not valid JSON" --boxes ${_sample}/bad/boxes_malformed.json)
  fishproj_pose_fails(box_outside_image "outside the image"
                      --boxes ${_sample}/bad/boxes_outside_image.json)
  fishproj_pose_fails(box_outside_lens "cannot unproject"
                      --boxes ${_sample}/bad/boxes_outside_lens.json)
  fishproj_pose_fails(missing_model "bash scripts/setup_models.sh" --model-dir ${_out}/no_models)
  fishproj_pose_fails(layout_mismatch "output layout does not match"
                      --model ${PROJECT_SOURCE_DIR}/models/blazepose_lite.onnx
                      --joint-names ${_sample}/blazepose_joint_names.txt)
endif()
