# The HTTP and WebSocket edge: parse and validate, call core, serialise.

# Shared by REST and WebSocket: the telemetry schema, errors, strict request
# parsing, the command path, the config store.
add_library(mecanumd_edge STATIC
  telemetry_json.cpp
  request_json.cpp
  percent_decode.cpp
  command_service.cpp
  motion_service.cpp
  config_store.cpp
  edge/auth.cpp
  edge/edge_policy.cpp
)
target_include_directories(mecanumd_edge PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mecanumd_edge PUBLIC mecanumd_kinematics mecanumd_config nlohmann_json::nlohmann_json)
if(TARGET mecanumd_loop)
  target_link_libraries(mecanumd_edge PUBLIC mecanumd_loop)
endif()

# WebSocket (Boost.Beast): server/ws/CMakeLists.txt defines mecanumd_ws.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ws/CMakeLists.txt)
  add_subdirectory(ws)
endif()

# ---- REST (cpp-httplib) and the mecanumd executable ----
# The REST routes live in their own library so the WebSocket library, which
# links mecanumd_edge, does not pull in cpp-httplib.

# server/openapi.json is embedded as a string; editing it re-runs the configure step.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json MECANUMD_OPENAPI_JSON)
configure_file(http/openapi_json.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_json.cpp @ONLY)

add_library(mecanumd_http STATIC
  http/router.cpp
  http/http_metrics.cpp
  http/http_server.cpp
  http/http_front.cpp
  http/head_scanner.cpp
  http/routes_state.cpp
  http/routes_commands.cpp
  http/routes_motion.cpp
  http/routes_config.cpp
  http/routes_kinematics.cpp
  http/routes_metrics.cpp
  http/routes_openapi.cpp
  http/static_files.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_json.cpp
  options.cpp
)
target_link_libraries(mecanumd_http PUBLIC mecanumd_edge PkgConfig::HTTPLIB spdlog::spdlog Threads::Threads)

# ---- VDA 5050 over MQTT (libmosquitto): server/fleet ----
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
add_library(mecanumd_fleet_server STATIC
  fleet/mqtt_client.cpp
  fleet/fleet_service.cpp
)
target_link_libraries(mecanumd_fleet_server PUBLIC mecanumd_edge mecanumd_fleet PkgConfig::MOSQUITTO spdlog::spdlog Threads::Threads)

if(TARGET mecanumd_loop_logging)
  add_executable(mecanumd main.cpp)
  target_link_libraries(mecanumd PRIVATE mecanumd_http mecanumd_loop_logging mecanumd_fleet_server)
  if(TARGET mecanumd_ws)
    target_link_libraries(mecanumd PRIVATE mecanumd_ws)
    target_compile_definitions(mecanumd PRIVATE MECANUMD_HAVE_WS=1)
  endif()
endif()
