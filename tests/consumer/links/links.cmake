# consumer_links: one translation unit per public camera header, each including that header
# alone and instantiating what it declares (every model's project / unproject with and without
# Jacobians, AnyCamera's, and the batch functions over every model), linked into one program
# that runs them. A header that uses a function of an Eigen module it does not include (such as
# MatrixBase::inverse() from <Eigen/LU>) compiles, warns at most, and fails to link here. -O0:
# the check is the link, which optimisation does not change, and -O0 compiles faster.
set(_links_dir ${CMAKE_CURRENT_LIST_DIR})
set(_links_models
    pinhole:Pinhole equidistant:Equidistant double_sphere:DoubleSphere
    central_cylindrical:CentralCylindrical equidistant_cylindrical:EquidistantCylindrical
    kannala_brandt4:KannalaBrandt4 unified:UnifiedCamera extended_unified:ExtendedUnifiedCamera
    field_of_view:FieldOfView pinhole_radtan:PinholeRadTan omnidirectional:Omnidirectional)
set(_links_sources ${_links_dir}/any_camera.cpp ${_links_dir}/batch.cpp)
set(DECLARATIONS "bool links_any_camera();\nbool links_batch();\n")
set(CHECKS "{\"any_camera\", links_any_camera}, {\"batch\", links_batch}")
foreach(_entry IN LISTS _links_models)
  string(REPLACE ":" ";" _pair ${_entry})
  list(GET _pair 0 HEADER)
  list(GET _pair 1 CLASS)
  configure_file(${_links_dir}/model.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/links_${HEADER}.cpp @ONLY)
  list(APPEND _links_sources ${CMAKE_CURRENT_BINARY_DIR}/links_${HEADER}.cpp)
  string(APPEND DECLARATIONS "bool links_${HEADER}();\n")
  string(APPEND CHECKS ", {\"${HEADER}\", links_${HEADER}}")
endforeach()
configure_file(${_links_dir}/main.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/links_main.cpp @ONLY)
add_executable(consumer_links ${CMAKE_CURRENT_BINARY_DIR}/links_main.cpp ${_links_sources})
target_link_libraries(consumer_links PRIVATE fishproj::fishproj)
target_compile_options(consumer_links PRIVATE -O0)
