# The real mecanumd binary on the SocketCAN backend (label "can"): simulated
# nodes in the test process on a frame socketpair, handed over with --can-fd.
if(NOT TARGET mecanumd OR NOT TARGET mecanumd_ws_test_support)
  return()
endif()
add_executable(can_e2e_test can_e2e_test.cpp)
target_link_libraries(can_e2e_test PRIVATE mecanumd_server_test_support mecanumd_ws_test_support mecanumd_cansim mecanumd_config
                      PkgConfig::HTTPLIB nlohmann_json::nlohmann_json GTest::gtest_main Threads::Threads)
target_include_directories(can_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(can_e2e_test mecanumd)
gtest_discover_tests(can_e2e_test TEST_PREFIX "can_e2e."
  PROPERTIES LABELS can TIMEOUT 120
             ENVIRONMENT MECANUMD_CONTRACT_LOG=${MECANUMD_CONTRACT_LOG}
             FIXTURES_REQUIRED rest_exchanges
  DISCOVERY_TIMEOUT 30)
