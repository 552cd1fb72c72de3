# Tests of core/kinematics/: one executable per header, run by ctest -L kinematics.
set(MECANUMD_KINEMATICS_TESTS
  types_test
  wheel_geometry_test
  kinematics_test
  saturation_test
  feasible_region_test
  odometry_test
  wpilib_vectors_test  # independent vectors from WPILib's own Mecanum tests
)
foreach(name IN LISTS MECANUMD_KINEMATICS_TESTS)
  set(target kinematics_${name})
  if(name STREQUAL "kinematics_test")
    set(target kinematics_test)
  endif()
  add_executable(${target} ${name}.cpp)
  target_link_libraries(${target} PRIVATE mecanumd_kinematics mecanumd_config GTest::gmock GTest::gtest_main)
  # The tests read the presets in config/ of the source tree.
  target_compile_definitions(${target} PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${target} TEST_PREFIX "kinematics." PROPERTIES LABELS kinematics)
endforeach()
