# Black-box REST suite: starts the real mecanumd binary on free ports and
# drives it over HTTP. Label "rest".
if(NOT TARGET mecanumd)
  return()
endif()

add_executable(rest_api_test
  endpoints_test.cpp
  motion_test.cpp
  malformed_test.cpp
  auth_test.cpp
  startup_test.cpp
  static_files_test.cpp
  command_service_test.cpp
  faults_test.cpp
  security_test.cpp
  edge_test.cpp
)
target_link_libraries(rest_api_test PRIVATE mecanumd_server_test_support mecanumd_http PkgConfig::HTTPLIB nlohmann_json::nlohmann_json GTest::gtest_main)
target_include_directories(rest_api_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(rest_api_test PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MECANUMD_BINARY="$<TARGET_FILE:mecanumd>")
add_dependencies(rest_api_test mecanumd)
# Each exchange goes to the contract log; tests/contract validates it afterwards.
gtest_discover_tests(rest_api_test
  PROPERTIES LABELS rest TIMEOUT 60
             ENVIRONMENT MECANUMD_CONTRACT_LOG=${MECANUMD_CONTRACT_LOG}
             FIXTURES_REQUIRED rest_exchanges
  DISCOVERY_TIMEOUT 30
)

# The docs' curl examples and examples/drive_square.sh, run against a live server.
add_executable(json_check json_check.cpp)
target_link_libraries(json_check PRIVATE nlohmann_json::nlohmann_json)
add_test(NAME rest_doc_examples
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_examples.sh $<TARGET_FILE:mecanumd> $<TARGET_FILE:json_check>)
add_test(NAME rest_drive_square
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_drive_square.sh $<TARGET_FILE:mecanumd>)
set_tests_properties(rest_doc_examples rest_drive_square PROPERTIES LABELS rest TIMEOUT 90)
