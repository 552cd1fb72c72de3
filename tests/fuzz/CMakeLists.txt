# libFuzzer targets (the fuzz preset, Debian clang): the libraries are built
# with -fsanitize=fuzzer-no-link,address,undefined (CMAKE_CXX_FLAGS of the
# preset), the targets link libFuzzer's main. scripts/fuzz.sh builds and runs
# them; docs/reliability.md says what each asserts.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "MECANUMD_BUILD_FUZZ needs clang (libFuzzer): configure with the fuzz preset")
endif()

# The WebSocket protocol without its Beast transport (ws_server.cpp is not
# needed to fuzz the message handler, and costs the most to compile).
add_library(mecanumd_fuzz_ws_protocol STATIC ${PROJECT_SOURCE_DIR}/server/ws/ws_protocol.cpp)
target_link_libraries(mecanumd_fuzz_ws_protocol PUBLIC mecanumd_edge)

set(MECANUMD_FUZZ_TARGETS fuzz_rest_bodies fuzz_config fuzz_ws_messages fuzz_can_frames fuzz_motion_requests)
foreach(target ${MECANUMD_FUZZ_TARGETS})
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_rest_bodies PRIVATE mecanumd_edge)
target_link_libraries(fuzz_config PRIVATE mecanumd_edge)
target_link_libraries(fuzz_ws_messages PRIVATE mecanumd_fuzz_ws_protocol)
target_link_libraries(fuzz_can_frames PRIVATE mecanumd_edge)
target_link_libraries(fuzz_motion_requests PRIVATE mecanumd_edge)

add_custom_target(fuzzers DEPENDS ${MECANUMD_FUZZ_TARGETS})
