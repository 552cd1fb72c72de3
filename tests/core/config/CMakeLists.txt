# Tests of core/config/ (the JSON schema and loader), run by ctest -L config.
add_executable(config_json_test config_json_test.cpp)
target_link_libraries(config_json_test PRIVATE mecanumd_config GTest::gmock GTest::gtest_main)
# The tests read the presets in config/ of the source tree.
target_compile_definitions(config_json_test PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(config_json_test TEST_PREFIX "config." PROPERTIES LABELS config)
