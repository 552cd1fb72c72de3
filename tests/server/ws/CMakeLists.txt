# WebSocket tests (ctest label "ws"): a real Beast client against WsServer
# in-process and against the real mecanumd binary.

# The Beast test client. Beast is compiled here once, not in every test file.
add_library(mecanumd_ws_test_support STATIC
  ws_test_client.cpp
)
target_include_directories(mecanumd_ws_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(mecanumd_ws_test_support SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
target_link_libraries(mecanumd_ws_test_support PUBLIC nlohmann_json::nlohmann_json PRIVATE Boost::headers Threads::Threads)

add_executable(ws_outbox_test ws_outbox_test.cpp)
target_link_libraries(ws_outbox_test PRIVATE mecanumd_ws GTest::gtest_main)
gtest_discover_tests(ws_outbox_test PROPERTIES LABELS tsan)

add_executable(ws_server_test ws_server_test.cpp)
target_compile_definitions(ws_server_test PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ws_server_test PRIVATE mecanumd_ws mecanumd_ws_test_support GTest::gtest_main)
gtest_discover_tests(ws_server_test PROPERTIES LABELS tsan TIMEOUT 60)
mecanumd_tsan_tests(ws_outbox_test ws_server_test)

# End to end against the real binary (built by server/CMakeLists.txt).
if(TARGET mecanumd)
  add_executable(ws_e2e_test ws_e2e_test.cpp)
  target_link_libraries(ws_e2e_test PRIVATE mecanumd_ws_test_support mecanumd_server_test_support PkgConfig::HTTPLIB GTest::gtest_main Threads::Threads)
  add_dependencies(ws_e2e_test mecanumd)
  gtest_discover_tests(ws_e2e_test PROPERTIES LABELS ws TIMEOUT 120)

  # Whole-process faults: SIGTERM while moving, SIGSTOP/SIGCONT, a dropped
  # commander, a flooded edge.
  add_executable(process_faults_test process_faults_test.cpp)
  target_link_libraries(process_faults_test PRIVATE mecanumd_ws_test_support mecanumd_server_test_support GTest::gtest_main Threads::Threads)
  add_dependencies(process_faults_test mecanumd)
  gtest_discover_tests(process_faults_test PROPERTIES LABELS ws TIMEOUT 120)

  # The bad-input catalogue of the WebSocket side (raw frames; no Beast).
  add_executable(ws_malformed_test ws_malformed_test.cpp)
  target_link_libraries(ws_malformed_test PRIVATE mecanumd_server_test_support GTest::gtest_main Threads::Threads)
  add_dependencies(ws_malformed_test mecanumd)
  gtest_discover_tests(ws_malformed_test PROPERTIES LABELS ws TIMEOUT 60)

  add_executable(ws_security_test ws_security_test.cpp)
  target_link_libraries(ws_security_test PRIVATE mecanumd_ws_test_support mecanumd_server_test_support PkgConfig::HTTPLIB GTest::gtest_main Threads::Threads)
  add_dependencies(ws_security_test mecanumd)
  gtest_discover_tests(ws_security_test PROPERTIES LABELS ws TIMEOUT 120)
endif()

# The message handler without a transport (runs in the ASan preset too).
add_executable(ws_protocol_test ws_protocol_test.cpp)
target_compile_definitions(ws_protocol_test PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ws_protocol_test PRIVATE mecanumd_ws GTest::gtest_main)
gtest_discover_tests(ws_protocol_test PROPERTIES LABELS ws)
