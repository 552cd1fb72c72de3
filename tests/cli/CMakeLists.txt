# Tests of cli/ (mecanum-kin): they run the real binary. ctest -L cli.
add_executable(mecanum_kin_test mecanum_kin_test.cpp)
target_link_libraries(mecanum_kin_test PRIVATE mecanumd_config GTest::gmock GTest::gtest_main)
target_compile_definitions(mecanum_kin_test PRIVATE
  MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MECANUM_KIN_PATH="$<TARGET_FILE:mecanum-kin>")
add_dependencies(mecanum_kin_test mecanum-kin)
gtest_discover_tests(mecanum_kin_test TEST_PREFIX "cli." PROPERTIES LABELS cli)
