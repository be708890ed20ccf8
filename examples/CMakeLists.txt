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
target_link_libraries(fishproj_pose PRIVATE TBB::tbb fishproj_xnnpack)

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
  # One image runs OpenCV's threads (the detector's and the network's) on every core by default,
  # on --threads N where given.
  add_test(NAME example.pose.image_threads
           COMMAND sh -c "set -e; \"$0\" \"$@\" | grep -qx \"OpenCV threads: $(nproc)\"; \"$0\" \"$@\" --threads 1 | grep -qx 'OpenCV threads: 1'; echo threads ok"
                   $<TARGET_FILE:fishproj_pose> ${_pose_args} --verbose)
  set_tests_properties(example.pose.image_threads PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "threads ok")
  # A box on nobody (black, beside the photo): the network's presence is below --min-presence,
  # so it is listed under "skipped" with the reason, and the other person is written (status 0).
  add_test(NAME example.pose.skips_nobody
           COMMAND sh -c "\"$0\" \"$@\" && grep -q '\"reason\": \"presence 0.[0-4][0-9] is below the minimum 0.50\"' ${_out}/poses_nobody.json"
                   $<TARGET_FILE:fishproj_pose> --image ${_out}/sample/basketball_ds.png
                   --camera ${_sample}/camera.json --boxes ${_sample}/boxes_with_nobody.json
                   --tilt 0 --out ${_out}/poses_nobody.json)
  set_tests_properties(example.pose.skips_nobody PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "1 people ->")
  fishproj_pose_fails(layout_mismatch "output layout does not match"
                      --model ${PROJECT_SOURCE_DIR}/models/blazepose_lite.onnx
                      --joint-names ${_sample}/blazepose_joint_names.txt)
  # The network runtimes (examples/common/runtime.hpp): the default (XNNPACK where the build has
  # it) and OpenCV DNN each name themselves in the JSON; without XNNPACK, asking for it says why.
  fishproj_pose_fails(unknown_runtime "unknown runtime .tflite. (known: opencv, xnnpack)"
                      --runtime tflite)
  if(FISHPROJ_HAVE_XNNPACK_RUNTIME)
    set(_runtimes opencv xnnpack)
  else()
    set(_runtimes opencv)
    fishproj_pose_fails(xnnpack_absent "this build has no XNNPACK runtime: " --runtime xnnpack)
  endif()
  list(GET _runtimes -1 _default_runtime)
  foreach(r IN ITEMS default ${_runtimes})
    set(_want ${r})
    set(_arg --runtime ${r})
    if(r STREQUAL "default")
      set(_want ${_default_runtime})
      set(_arg)
    endif()
    add_test(NAME example.pose.runtime_${r}
             COMMAND sh -c "\"$0\" \"$@\" && grep -q '\"runtime\": \"${_want}\"' ${_out}/poses_${r}.json && echo runtime ok"
                     $<TARGET_FILE:fishproj_pose> --image ${_out}/sample/basketball_ds.png
                     --camera ${_sample}/camera.json --boxes ${_sample}/boxes.json
                     --out ${_out}/poses_${r}.json ${_arg})
    set_tests_properties(example.pose.runtime_${r} PROPERTIES DEPENDS example.make_sample
                         PASS_REGULAR_EXPRESSION "runtime ok")
  endforeach()
endif()

# fishproj_pose's detection and streams (examples/common/stream.hpp, unit-tested with a fake
# network in tests/test_stream.cpp): the still sample with --detect hog; the sample stream (6
# frames of opencv-doc's vtest.avi in the sample lens) gives 6 JSON lines in frame order, the
# same with 1 and 2 threads, and an overlay video; BlazePose's detector in the stream; a folder
# with a file that is not an image reports it, writes its line with "error" and goes on; the
# user's ONNX detector in YOLOv8's layout; bad streams and detectors are errors.
if(FISHPROJ_BUILD_TESTS)
  set(_stream ${_out}/stream)
  file(MAKE_DIRECTORY ${_stream})
  set(_camera ${PROJECT_SOURCE_DIR}/examples/data/sample/camera.json)
  # The README's main commands: BlazePose's detector through the panorama of the level sample
  # (--tilt 0) and of the ceiling sample (--tilt 90) finds both people of each, with aligned
  # crops.
  add_test(NAME example.pose.detect_blazepose
           COMMAND fishproj_pose --image ${_out}/sample/basketball_ds.png --camera ${_camera}
                   --detect blazepose --tilt 0 --out ${_out}/poses_blazepose.json)
  set_tests_properties(example.pose.detect_blazepose PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "person 1: [A-Z]+ crop .aligned.*2 people ->")
  add_test(NAME example.pose.ceiling
           COMMAND fishproj_pose --image ${_out}/sample/ceiling_ds.png
                   --camera ${PROJECT_SOURCE_DIR}/examples/data/sample/ceiling_camera.json
                   --detect blazepose --tilt 90 --out ${_out}/poses_ceiling.json)
  set_tests_properties(example.pose.ceiling PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "person 1: [A-Z]+ crop .aligned.*2 people ->")
  add_test(NAME example.make_sample.video
           COMMAND fishproj_make_sample --video ${_stream}/vtest_ds.avi --frames 6)
  add_test(NAME example.pose.detect
           COMMAND sh -c "\"$0\" \"$@\" && grep -q '\"name\": \"hog\"' ${_out}/poses_detect.json"
                   $<TARGET_FILE:fishproj_pose> --image ${_out}/sample/basketball_ds.png
                   --camera ${_camera} --detect hog --tilt 0 --out ${_out}/poses_detect.json)
  set_tests_properties(example.pose.detect PROPERTIES DEPENDS example.make_sample
                       PASS_REGULAR_EXPRESSION "person 0: [A-Z]+ crop.*score")
  # With tracking (the default): both people of the sample stream keep ids 0 and 1 on all 6
  # frames, the detector runs on frame 0 alone (then the tracks' crops carry them), no track's
  # root ray turns by 5 deg or more between frames (the two people are 23 deg apart; the steps
  # are up to 1.2 deg; tests/python/check_tracks.py), and 1 and 2 threads give the same bytes. With
  # --smooth off the first frame is the same (a filter returns its first sample as it is) and the
  # third is not. With --detect-interval 2 the detector runs on frames 0, 2 and 4 and the ids
  # stay. --tracking off: frames in parallel, no ids.
  set(_check_tracks "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/python/check_tracks.py")
  add_test(NAME example.pose.stream_threads
           COMMAND sh -c "set -e; for n in 1 2; do \"$0\" \"$@\" --threads $n --out ${_stream}/t$n.jsonl --overlay-video ${_stream}/t$n.mp4; done; test $(wc -l < ${_stream}/t1.jsonl) -eq 6; cmp ${_stream}/t1.jsonl ${_stream}/t2.jsonl; test \"$(grep -o '\"frame\":[0-9]*' ${_stream}/t1.jsonl | cut -d: -f2 | tr '\\n' ' ')\" = \"$(seq 0 5 | tr '\\n' ' ')\"; test -s ${_stream}/t2.mp4; ${_check_tracks} ${_stream}/t1.jsonl --frames 6 --ids 0,1 --detector-frames 0; \"$0\" \"$@\" --smooth off --max-frames 3 --out ${_stream}/raw.jsonl; test \"$(head -1 ${_stream}/raw.jsonl)\" = \"$(head -1 ${_stream}/t1.jsonl)\"; test \"$(sed -n 3p ${_stream}/raw.jsonl)\" != \"$(sed -n 3p ${_stream}/t1.jsonl)\"; echo stream ok"
                   $<TARGET_FILE:fishproj_pose> --video ${_stream}/vtest_ds.avi
                   --camera ${_camera} --detect hog --tilt 20)
  set_tests_properties(example.pose.stream_threads PROPERTIES DEPENDS example.make_sample.video
                       PASS_REGULAR_EXPRESSION "tracks ok.*stream ok")
  add_test(NAME example.pose.stream_detect_interval
           COMMAND sh -c "set -e; \"$0\" \"$@\" --detect-interval 2 --out ${_stream}/interval.jsonl; ${_check_tracks} ${_stream}/interval.jsonl --frames 6 --ids 0,1 --detector-frames 0,2,4; \"$0\" \"$@\" --tracking off --max-frames 2 --threads 2 --out ${_stream}/off.jsonl; test $(grep -c '\"people\":\\[{' ${_stream}/off.jsonl) -eq 2; test $(grep -c 'track_id' ${_stream}/off.jsonl) -eq 0; echo interval ok"
                   $<TARGET_FILE:fishproj_pose> --video ${_stream}/vtest_ds.avi
                   --camera ${_camera} --detect hog --tilt 20)
  set_tests_properties(example.pose.stream_detect_interval PROPERTIES
                       DEPENDS example.make_sample.video PASS_REGULAR_EXPRESSION "tracks ok.*interval ok")
  # The sample stream with its frame 3 made undecodable (tests/python/corrupt_avi.py): that
  # frame is an error line, and the tracks go on through it: frames 4 and 5 come from the
  # tracks' crops, with ids 0 and 1, the detector on frame 0 alone.
  add_test(NAME example.pose.stream_corrupt_frame
           COMMAND sh -c "set -e; /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/python/corrupt_avi.py ${_stream}/vtest_ds.avi ${_stream}/corrupt.avi 3; \"$0\" \"$@\"; ${_check_tracks} ${_stream}/corrupt.jsonl --frames 6 --ids 0,1 --detector-frames 0 --error-frames 3; echo corrupt ok"
                   $<TARGET_FILE:fishproj_pose> --video ${_stream}/corrupt.avi --camera ${_camera}
                   --detect hog --tilt 20 --threads 2 --out ${_stream}/corrupt.jsonl)
  set_tests_properties(example.pose.stream_corrupt_frame PROPERTIES
                       DEPENDS example.make_sample.video PASS_REGULAR_EXPRESSION "tracks ok.*corrupt ok")
  # (--tilt 0: HOG through the level panorama, 1 view; without an up HOG searches pinhole views
  # at every roll, about 100 s of CPU a full-size frame.)
  add_test(NAME example.pose.stream_broken_frame
           COMMAND sh -c "set -e; rm -rf ${_stream}/folder; mkdir -p ${_stream}/folder; cp ${_out}/sample/basketball_ds.png ${_stream}/folder/a.png; echo broken > ${_stream}/folder/b.png; cp ${_out}/sample/basketball_ds.png ${_stream}/folder/c.png; \"$0\" \"$@\" 2> ${_stream}/folder.log; cat ${_stream}/folder.log; grep -q 'frame 1 (.*b.png): cannot read image' ${_stream}/folder.log; test $(wc -l < ${_stream}/folder.jsonl) -eq 3; test $(grep -c '\"error\"' ${_stream}/folder.jsonl) -eq 1; sed -n 3p ${_stream}/folder.jsonl | grep -q '\"people\":\\[{'; echo folder ok"
                   $<TARGET_FILE:fishproj_pose> --images ${_stream}/folder --camera ${_camera}
                   --detect hog --tilt 0 --out ${_stream}/folder.jsonl)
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
  fishproj_pose_stream_fails(detect_options_without_onnx "are for --detect onnx:FILE"
                             --image ${_out}/sample/basketball_ds.png --detect hog
                             --detect-size 64)
  # BlazePose's detector in a stream: 3 frames on 2 threads, one JSON line each in frame order,
  # none with an error, every one naming the detector.
  add_test(NAME example.pose.stream_blazepose
           COMMAND sh -c "set -e; \"$0\" \"$@\"; test $(wc -l < ${_stream}/blazepose.jsonl) -eq 3; test \"$(grep -o '\"frame\":[0-9]*' ${_stream}/blazepose.jsonl | cut -d: -f2 | tr '\\n' ' ')\" = '0 1 2 '; test $(grep -c '\"error\"' ${_stream}/blazepose.jsonl) -eq 0; test $(grep -c '\"name\":\"blazepose\"' ${_stream}/blazepose.jsonl) -eq 3; echo stream ok"
                   $<TARGET_FILE:fishproj_pose> --video ${_stream}/vtest_ds.avi --camera ${_camera}
                   --detect blazepose --tilt 20 --max-frames 3 --threads 2
                   --out ${_stream}/blazepose.jsonl)
  set_tests_properties(example.pose.stream_blazepose PROPERTIES
                       DEPENDS example.make_sample.video PASS_REGULAR_EXPRESSION "stream ok")
  # --detect onnx:FILE on the tiny detectors of tests/ (tests/python/make_tiny_detector.py):
  # YOLOv8's layout decoded from its output's shape (its row 0, score 0.9, over the image's
  # centre: one person, kept whatever BlazePose's presence on it), a square output refused, a
  # bad --detect-size and --detect-objectness.
  if(TARGET test_detect_blazepose_model)
    set(_tiny ${PROJECT_BINARY_DIR}/tests/tiny_detector)
    add_test(NAME example.pose.detect_onnx_v8
             COMMAND fishproj_pose --image ${_out}/sample/basketball_ds.png --camera ${_camera}
                     --detect onnx:${_tiny}_v8.onnx --detect-size 64 --views raw
                     --min-presence 0 --out ${_out}/poses_onnx_v8.json)
    set_tests_properties(example.pose.detect_onnx_v8 PROPERTIES DEPENDS example.make_sample
                         PASS_REGULAR_EXPRESSION "person 0: [A-Z]+ crop.*score 0\\.90\n1 people ->")
    fishproj_pose_stream_fails(detect_onnx_square "output .1, 7, 7. is square"
                               --image ${_out}/sample/basketball_ds.png
                               --detect onnx:${_tiny}_square.onnx --detect-size 64)
    fishproj_pose_stream_fails(detect_onnx_bad_size "an input size is W or WxH"
                               --image ${_out}/sample/basketball_ds.png
                               --detect onnx:${_tiny}_v8.onnx --detect-size 64x0)
    fishproj_pose_stream_fails(detect_onnx_bad_objectness "objectness must be auto, yes or no"
                               --image ${_out}/sample/basketball_ds.png
                               --detect onnx:${_tiny}_v8.onnx --detect-objectness maybe)
    set_tests_properties(example.pose.detect_onnx_square example.pose.detect_onnx_bad_size
                         example.pose.detect_onnx_bad_objectness
                         PROPERTIES DEPENDS example.make_sample)
  endif()
  # The orientation and presence options' bad values.
  foreach(_bad IN ITEMS "0,0,0:must not be zero" "1,nan,0:needs three finite numbers"
                        "1,2:needs three finite numbers" "1,2,3,4:needs three finite numbers"
                        "x,1,0:needs three finite numbers")
    string(REPLACE ":" ";" _pair "${_bad}")
    list(GET _pair 0 _value)
    list(GET _pair 1 _message)
    string(MAKE_C_IDENTIFIER "${_value}" _id)
    fishproj_pose_stream_fails(bad_up_${_id} "--up ${_message}"
                               --image ${_out}/sample/basketball_ds.png --detect hog --up ${_value})
  endforeach()
  fishproj_pose_stream_fails(up_and_tilt "give at most one of --up and --tilt"
                             --image ${_out}/sample/basketball_ds.png --detect hog --up 0,-1,0
                             --tilt 10)
  fishproj_pose_stream_fails(bad_tilt "--tilt must be in .-90, 90."
                             --image ${_out}/sample/basketball_ds.png --detect hog --tilt 95)
  fishproj_pose_stream_fails(bad_min_presence "--min-presence must be in .0, 1."
                             --image ${_out}/sample/basketball_ds.png --detect hog
                             --min-presence 1.5)
  fishproj_pose_stream_fails(negative_min_presence "--min-presence must be in .0, 1."
                             --image ${_out}/sample/basketball_ds.png --detect hog
                             --min-presence -0.1)
  fishproj_pose_stream_fails(nan_min_presence "--min-presence must be in .0, 1."
                             --image ${_out}/sample/basketball_ds.png --detect hog
                             --min-presence nan)
  # A value one of CLI11's validators refuses ends with status 1 as well (CLI11's own is 105).
  fishproj_pose_stream_fails(bad_network_threads "--network-threads: Value 0 not in range"
                             --image ${_out}/sample/basketball_ds.png --detect hog
                             --network-threads 0)
  fishproj_pose_stream_fails(bad_pinhole_fov "--pinhole-fov must be in .0, 170."
                             --image ${_out}/sample/basketball_ds.png --detect hog
                             --pinhole-fov 180)
  # The tracking options' bad values and misuses.
  fishproj_pose_stream_fails(detect_interval_zero "--detect-interval must be at least 1, not 0"
                             --video ${_stream}/vtest_ds.avi --detect hog --detect-interval 0)
  fishproj_pose_stream_fails(detect_interval_negative
                             "--detect-interval must be at least 1, not -3"
                             --video ${_stream}/vtest_ds.avi --detect hog --detect-interval -3)
  fishproj_pose_stream_fails(tracking_with_image "--tracking, --detect-interval and --smooth are for"
                             --image ${_out}/sample/basketball_ds.png --detect hog --tracking on)
  fishproj_pose_stream_fails(bad_tracking "--tracking must be on or off, not .yes."
                             --video ${_stream}/vtest_ds.avi --detect hog --tracking yes)
  fishproj_pose_stream_fails(interval_without_tracking
                             "--detect-interval and --smooth on need --tracking on"
                             --video ${_stream}/vtest_ds.avi --detect hog --tracking off
                             --detect-interval 5)
endif()
