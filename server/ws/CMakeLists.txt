# WebSocket endpoint /api/v1/ws (Boost.Beast, header-only). Beast is confined
# to ws_server.cpp so only one translation unit pays its compile time; the
# protocol, the send-queue policy and the upgrade checks are plain C++.
add_library(mecanumd_ws STATIC
  ws_protocol.cpp
  ws_outbox.cpp
  ws_upgrade.cpp
  ws_server.cpp
)
target_include_directories(mecanumd_ws PUBLIC ${PROJECT_SOURCE_DIR})
# Beast headers are not -Wpedantic clean everywhere: include them as SYSTEM.
target_include_directories(mecanumd_ws SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
target_link_libraries(mecanumd_ws PUBLIC mecanumd_edge Boost::headers Threads::Threads PRIVATE spdlog::spdlog)
target_compile_definitions(mecanumd_ws PRIVATE BOOST_ASIO_NO_DEPRECATED)
