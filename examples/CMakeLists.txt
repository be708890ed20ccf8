# Example programs: every examples/*.cpp becomes fishproj_<name>. They may use OpenCV, Ceres,
# CLI11 and the io layer.
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d dnn objdetect videoio aruco)
find_package(CLI11 REQUIRED)
# fishproj_pose's streams run frames in parallel with oneTBB (Debian's libtbb-dev).
find_package(TBB REQUIRED)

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
target_link_libraries(fishproj_pose PRIVATE TBB::tbb)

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

  # fishproj_calibrate: the README's AprilGrid demo (rendered through the 195 deg DS lens, half
  # the views partial, the second pass through perspective views towards the rim); opencv-doc's
  # chessboard photos fitted with OpenCV's model and written as OpenCV's YAML.
  set(_targets ${PROJECT_SOURCE_DIR}/examples/data/targets)
  set(_opencv_data /usr/share/doc/opencv-doc/examples/data)
  add_test(NAME example.calibrate.aprilgrid
           COMMAND fishproj_calibrate --target ${_targets}/aprilgrid.yaml
                   --out ${_out}/aprilgrid.json --report ${_out}/aprilgrid_report.png)
  set_tests_properties(example.calibrate.aprilgrid PROPERTIES TIMEOUT 600
                       PASS_REGULAR_EXPRESSION "rim views .*demo truth")
  add_test(NAME example.calibrate.photos_opencv
           COMMAND sh -c "rm -rf ${_out}/photos && mkdir -p ${_out}/photos && cp ${_opencv_data}/left[0-9][0-9].jpg ${_out}/photos/ && \"$0\" \"$@\""
                   $<TARGET_FILE:fishproj_calibrate> --images ${_out}/photos --rows 6 --cols 9
                   --square 0.025 --model radtan --opencv ${_out}/photos_radtan.yaml)
  set_tests_properties(example.calibrate.photos_opencv PROPERTIES TIMEOUT 600
                       PASS_REGULAR_EXPRESSION "found in 13 of 13 images.*total: RMS 0\\.(19|20)[0-9]* px.*wrote .*photos_radtan.yaml \\(OpenCV")
  # fishproj_calibrate on bad input: exit status 1 and a message that says what is wrong, each
  # before any image is searched. (No single quotes in `regex`.)
  set(_bad_targets ${PROJECT_SOURCE_DIR}/tests/data/targets)
  function(fishproj_calibrate_fails name regex)
    add_test(NAME example.calibrate.${name}
             COMMAND sh -c "out=$(\"$0\" \"$@\" 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q -e '${regex}'"
                     $<TARGET_FILE:fishproj_calibrate> ${ARGN})
  endfunction()
  fishproj_calibrate_fails(missing_field "missing_field.yaml: tagSize: missing"
                           --target ${_bad_targets}/missing_field.yaml)
  fishproj_calibrate_fails(negative_field "tagSize: must be > 0, got -0.04"
                           --target ${_bad_targets}/negative_field.yaml)
  fishproj_calibrate_fails(unknown_type "target_type: unknown target type .circlegrids."
                           --target ${_bad_targets}/unknown_type.yaml)
  fishproj_calibrate_fails(unknown_dictionary "dictionary .DICT_9X9_100. is not one of OpenCV"
                           --target ${_bad_targets}/unknown_dictionary.yaml)
  fishproj_calibrate_fails(target_and_rows "give either --target FILE or the chessboard"
                           --target ${_targets}/aprilgrid.yaml --rows 5)
  fishproj_calibrate_fails(radtan_to_kalibr "k3 cannot be written: Kalibr.s radtan has k1 k2 r1 r2"
                           --model radtan --kalibr ${_out}/never.yaml)
  fishproj_calibrate_fails(ds_to_opencv "model .ds. has no OpenCV equivalent"
                           --model ds --opencv ${_out}/never.yaml)
  # A folder of images without the target: two photos of opencv-doc.
  add_test(NAME example.calibrate.no_target
           COMMAND sh -c "rm -rf ${_out}/no_target && mkdir -p ${_out}/no_target && cp ${_opencv_data}/basketball1.png ${_opencv_data}/basketball2.png ${_out}/no_target/ && out=$(\"$0\" \"$@\" 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q -e 'none of the 2 images holds a usable aprilgrid'"
                   $<TARGET_FILE:fishproj_calibrate> --images ${_out}/no_target
                   --target ${_targets}/aprilgrid.yaml)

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

# fishproj_pose's detection and streams (examples/common/stream.hpp, unit-tested with a fake
# network in tests/test_stream.cpp): the still sample with --detect hog; the sample stream (20
# frames of opencv-doc's vtest.avi in the sample lens) gives 20 JSON lines in frame order, the
# same with 1 and 2 threads, and an overlay video; a folder with a file that is not an image
# reports it, writes its line with "error" and goes on; bad streams and detectors are errors.
if(FISHPROJ_BUILD_TESTS)
  set(_stream ${_out}/stream)
  file(MAKE_DIRECTORY ${_stream})
  set(_camera ${PROJECT_SOURCE_DIR}/examples/data/sample/camera.json)
  # The README's main command: BlazePose's detector through pinhole views finds both people.
  add_test(NAME example.pose.detect_blazepose
           COMMAND fishproj_pose --image ${_out}/sample/basketball_ds.png --camera ${_camera}
                   --detect blazepose --views pinhole --out ${_out}/poses_blazepose.json)
  set_tests_properties(example.pose.detect_blazepose PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "2 people ->")
  add_test(NAME example.make_sample.video
           COMMAND fishproj_make_sample --video ${_stream}/vtest_ds.avi --frames 6)
  add_test(NAME example.pose.detect
           COMMAND sh -c "\"$0\" \"$@\" && grep -q '\"name\": \"hog\"' ${_out}/poses_detect.json"
                   $<TARGET_FILE:fishproj_pose> --image ${_out}/sample/basketball_ds.png
                   --camera ${_camera} --detect hog --out ${_out}/poses_detect.json)
  set_tests_properties(example.pose.detect PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "person 0: [A-Z]+ crop.*score")
  add_test(NAME example.pose.stream_threads
           COMMAND sh -c "set -e; for n in 1 2; do \"$0\" \"$@\" --threads $n --out ${_stream}/t$n.jsonl --overlay-video ${_stream}/t$n.mp4; done; test $(wc -l < ${_stream}/t1.jsonl) -eq 6; cmp ${_stream}/t1.jsonl ${_stream}/t2.jsonl; test \"$(grep -o '\"frame\":[0-9]*' ${_stream}/t1.jsonl | cut -d: -f2 | tr '\\n' ' ')\" = \"$(seq 0 5 | tr '\\n' ' ')\"; test -s ${_stream}/t2.mp4; echo stream ok"
                   $<TARGET_FILE:fishproj_pose> --video ${_stream}/vtest_ds.avi
                   --camera ${_camera} --detect hog --tilt 20)
  set_tests_properties(example.pose.stream_threads PROPERTIES DEPENDS example.make_sample.video
                       PASS_REGULAR_EXPRESSION "stream ok")
  add_test(NAME example.pose.stream_broken_frame
           COMMAND sh -c "set -e; rm -rf ${_stream}/folder; mkdir -p ${_stream}/folder; cp ${_out}/sample/basketball_ds.png ${_stream}/folder/a.png; echo broken > ${_stream}/folder/b.png; cp ${_out}/sample/basketball_ds.png ${_stream}/folder/c.png; \"$0\" \"$@\" 2> ${_stream}/folder.log; cat ${_stream}/folder.log; grep -q 'frame 1 (.*b.png): cannot read image' ${_stream}/folder.log; test $(wc -l < ${_stream}/folder.jsonl) -eq 3; test $(grep -c '\"error\"' ${_stream}/folder.jsonl) -eq 1; sed -n 3p ${_stream}/folder.jsonl | grep -q '\"people\":\\[{'; echo folder ok"
                   $<TARGET_FILE:fishproj_pose> --images ${_stream}/folder --camera ${_camera}
                   --detect hog --out ${_stream}/folder.jsonl)
  set_tests_properties(example.pose.stream_broken_frame PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "folder ok")
  # (No single quotes in `regex`: it goes into a single-quoted shell word.)
  function(fishproj_pose_stream_fails name regex)
    add_test(NAME example.pose.${name}
             COMMAND sh -c "out=$(\"$0\" \"$@\" 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q -e '${regex}'"
                     $<TARGET_FILE:fishproj_pose> --camera ${_camera} --out ${_stream}/bad.jsonl
                     ${ARGN})
  endfunction()
  file(MAKE_DIRECTORY ${_stream}/empty)
  fishproj_pose_stream_fails(empty_folder "folder .*empty. holds no file"
                             --images ${_stream}/empty --detect hog)
  fishproj_pose_stream_fails(unreadable_video "cannot read video .*camera.json.: OpenCV decodes"
                             --video ${_camera} --detect hog)
  fishproj_pose_stream_fails(missing_detector_model "detector model .*no_such.onnx. not found"
                             --video ${_stream}/vtest_ds.avi --detect onnx:${_stream}/no_such.onnx)
  set_tests_properties(example.pose.missing_detector_model PROPERTIES
                       DEPENDS example.make_sample.video)
  fishproj_pose_stream_fails(missing_blazepose_detector
                             "blazepose_detector.onnx. not found; make it with: bash scripts/setup_models.sh"
                             --image ${_out}/sample/basketball_ds.png --detect blazepose
                             --model-dir ${_stream}/empty)
  fishproj_pose_stream_fails(boxes_and_detect "give exactly one of --boxes"
                             --image ${_out}/sample/basketball_ds.png --detect hog
                             --boxes ${PROJECT_SOURCE_DIR}/examples/data/sample/boxes.json)
  fishproj_pose_stream_fails(no_input "give exactly one of --image, --video, --images"
                             --detect hog)
endif()
