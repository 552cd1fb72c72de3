# Tests of the SocketCAN backend (core/drive/can, core/drive/socketcan_drive):
# label "can". The loop-level ones also carry "loop".

function(mecanumd_can_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mecanumd_cansim mecanumd_loop GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/core/loop)
  gtest_discover_tests(${name} PROPERTIES LABELS can DISCOVERY_TIMEOUT 60)
  add_dependencies(can_tests ${name})
endfunction()

add_custom_target(can_tests)

mecanumd_can_test(can_protocol_test can/can_protocol_test.cpp)
mecanumd_can_test(can_socket_test can/can_socket_test.cpp)
mecanumd_can_test(socketcan_drive_test can/socketcan_drive_test.cpp)
mecanumd_can_test(socketcan_loop_test can/socketcan_loop_test.cpp)
mecanumd_can_test(socketcan_lifecycle_test can/socketcan_lifecycle_test.cpp)
# Replaces the global operator new/delete: its own binary.
mecanumd_can_test(socketcan_allocation_test can/socketcan_allocation_test.cpp)
target_link_libraries(socketcan_allocation_test PRIVATE ${CMAKE_DL_LIBS})
