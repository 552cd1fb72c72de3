# Tests of core/fleet/ (VDA 5050 parsing, the order state machine, the
# published messages), run by ctest -L fleet. No broker: pure code.
add_executable(fleet_core_test vda_messages_test.cpp order_machine_test.cpp vda_json_test.cpp)
target_link_libraries(fleet_core_test PRIVATE mecanumd_fleet GTest::gmock GTest::gtest_main)
target_compile_definitions(fleet_core_test PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(fleet_core_test TEST_PREFIX "fleet." PROPERTIES LABELS fleet)
