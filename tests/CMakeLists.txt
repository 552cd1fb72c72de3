include(GoogleTest)

# The concurrency tests ThreadSanitizer runs (the tsan preset: ctest labels
# "loop" and "tsan"; `cmake --build --target tsan_tests` builds just them):
# the loop, the WebSocket server and its outbox, the command service. One
# label each: gtest_discover_tests cannot pass a list of labels.
add_custom_target(tsan_tests)
function(mecanumd_tsan_tests)
  add_dependencies(tsan_tests ${ARGN})
endfunction()

# The REST suite appends every exchange here; tests/contract validates it against server/openapi.json.
set(MECANUMD_CONTRACT_LOG ${CMAKE_BINARY_DIR}/contract/rest_exchanges.jsonl)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/contract)
# Each area of the tree has its own tests folder mirroring it.
set(MECANUMD_TEST_DIRS core/kinematics core/config core/motion core/loop core/drive core/fleet server/support server/edge server/http server/rest server/ws server/motion server/can cli)
if(MECANUMD_BUILD_SYSTEM_TESTS)
  list(APPEND MECANUMD_TEST_DIRS web contract fleet deploy)
endif()
foreach(dir ${MECANUMD_TEST_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
