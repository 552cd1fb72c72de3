# WebSocket endpoint /api/v1/ws (Boost.Beast, header-only). Beast is confined
# to ws_server.cpp so only one translation unit pays its compile time.
add_library(mecanumd_ws STATIC
  ws_server.cpp
)
target_include_directories(mecanumd_ws PUBLIC ${PROJECT_SOURCE_DIR})
# Beast headers are not -Wpedantic clean everywhere: include them as SYSTEM.
target_include_directories(mecanumd_ws SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
target_link_libraries(mecanumd_ws PUBLIC mecanumd_edge Boost::headers Threads::Threads)
target_compile_definitions(mecanumd_ws PRIVATE BOOST_ASIO_NO_DEPRECATED BOOST_BEAST_USE_STD_STRING_VIEW)
