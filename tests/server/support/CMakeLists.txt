# Shared by the REST and WebSocket black-box suites: runs the real mecanumd
# binary on free ports and talks to it over HTTP.
if(NOT TARGET mecanumd)
  return()
endif()
add_library(mecanumd_server_test_support STATIC mecanumd_process.cpp)
target_include_directories(mecanumd_server_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(mecanumd_server_test_support PRIVATE
  MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MECANUMD_BINARY="$<TARGET_FILE:mecanumd>")
target_link_libraries(mecanumd_server_test_support PUBLIC PkgConfig::HTTPLIB nlohmann_json::nlohmann_json GTest::gtest)
add_dependencies(mecanumd_server_test_support mecanumd)
