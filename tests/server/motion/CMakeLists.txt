# Planned motion against the real mecanumd binary on the simulated drive
# (label "motion"): goto, path, plan preview, semantics, limits from telemetry.
if(NOT TARGET mecanumd OR NOT TARGET mecanumd_ws_test_support)
  return()
endif()
add_executable(motion_e2e_test motion_e2e_test.cpp)
target_link_libraries(motion_e2e_test PRIVATE mecanumd_server_test_support mecanumd_ws_test_support PkgConfig::HTTPLIB
                      nlohmann_json::nlohmann_json GTest::gtest_main Threads::Threads)
target_include_directories(motion_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(motion_e2e_test mecanumd)
# Each exchange goes to the contract log too (tests/contract validates it afterwards).
gtest_discover_tests(motion_e2e_test TEST_PREFIX "motion_e2e."
  PROPERTIES LABELS motion TIMEOUT 120
             ENVIRONMENT MECANUMD_CONTRACT_LOG=${MECANUMD_CONTRACT_LOG}
             FIXTURES_REQUIRED rest_exchanges
  DISCOVERY_TIMEOUT 30)
