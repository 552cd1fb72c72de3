# Tests of core/motion (label "motion"): path construction, the speed
# profile against an independent brute-force computation, the trajectory.
add_executable(motion_planner_test planner_test.cpp)
target_link_libraries(motion_planner_test PRIVATE mecanumd_motion mecanumd_config GTest::gtest GTest::gtest_main)
target_compile_definitions(motion_planner_test PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(motion_planner_test PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(motion_planner_test TEST_PREFIX "motion." PROPERTIES LABELS motion DISCOVERY_TIMEOUT 60)
