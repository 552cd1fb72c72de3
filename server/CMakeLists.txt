# The HTTP and WebSocket edge: parse and validate, call core, serialise.

# Shared by REST and WebSocket: the telemetry schema, errors, the command path, the config store.
add_library(mecanumd_edge STATIC
  telemetry_json.cpp
)
target_include_directories(mecanumd_edge PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mecanumd_edge PUBLIC mecanumd_kinematics mecanumd_config nlohmann_json::nlohmann_json)
if(TARGET mecanumd_loop)
  target_link_libraries(mecanumd_edge PUBLIC mecanumd_loop)
endif()

# REST (cpp-httplib) and the mecanumd executable: see the REST section below.
# WebSocket (Boost.Beast): server/ws/CMakeLists.txt defines mecanumd_ws.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ws/CMakeLists.txt)
  add_subdirectory(ws)
endif()
