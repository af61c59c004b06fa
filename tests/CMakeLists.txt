find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(vrquad_test_main OBJECT test_main.cpp)
target_link_libraries(vrquad_test_main PUBLIC Catch2::Catch2)

add_executable(vrquad_tests
  quadrature/test_rules.cpp
  quadrature/test_order_fit.cpp
  quadrature/test_table1.cpp
  quadrature/test_stability.cpp
  raycast/test_io.cpp
  raycast/test_fields.cpp
  raycast/test_camera.cpp
  raycast/test_caster.cpp
  raycast/test_scene.cpp
  raycast/test_verify.cpp
  raycast/test_packet.cpp)
target_link_libraries(vrquad_tests PRIVATE vrquad_test_main vrquad::quadrature vrquad::raycast vrquad_warnings)
catch_discover_tests(vrquad_tests)

# The installed package works from another project: install to a scratch prefix, then configure,
# build and run tests/consumer against it.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DPREFIX=${PROJECT_BINARY_DIR}/test-install -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)

if(VRQUAD_BUILD_STUDIES)
  add_test(NAME cli_help COMMAND vrquad --help)
  add_test(NAME cli_table1_help COMMAND vrquad table1 --help)
  add_test(NAME cli_bad_flag COMMAND vrquad table1 --levels 0)
  set_tests_properties(cli_bad_flag PROPERTIES WILL_FAIL ON)
  # Usage errors exit with status 2, exactly.
  add_test(NAME cli_usage_status COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad>
           -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/usage_status.cmake)
  # The quick study end to end: every row passes and every file is written.
  add_test(NAME study_table1_quick
           COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DOUT=${PROJECT_BINARY_DIR}/test-results/table1
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/table1_quick.cmake)
endif()

if(VRQUAD_BUILD_STUDIES)
  set(_scenes ${PROJECT_SOURCE_DIR}/studies/scenes)
  add_test(NAME cli_render_verify
           COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DSCENES=${_scenes}
                   -DOUT=${PROJECT_BINARY_DIR}/test-results/render_verify -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/render_verify.cmake)
  # Fig. 7 for vrquad, small: every expected order met in both projections, every file written.
  add_test(NAME study_refinement_quick
           COMMAND ${CMAKE_COMMAND} -DVRQUAD=$<TARGET_FILE:vrquad> -DOUT=${PROJECT_BINARY_DIR}/test-results/refinement
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/studies/refinement_quick.cmake)
endif()
