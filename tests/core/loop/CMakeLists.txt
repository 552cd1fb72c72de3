# Tests of core/loop and core/drive. Every test carries the label "loop"
# (the TSan preset runs exactly that label).

function(mecanumd_loop_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mecanumd_loop GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(${name} PROPERTIES LABELS loop DISCOVERY_TIMEOUT 60)
  add_dependencies(loop_tests ${name})
endfunction()

# `cmake --build --target loop_tests` builds just these (the TSan run of make test).
add_custom_target(loop_tests)

mecanumd_loop_test(loop_structures_test lock_free_test.cpp)
mecanumd_loop_test(loop_pieces_test accel_limit_test.cpp latency_stats_test.cpp)
mecanumd_loop_test(sim_drive_test sim_drive_test.cpp)
mecanumd_loop_test(control_loop_test control_loop_test.cpp)
mecanumd_loop_test(control_loop_thread_test control_loop_thread_test.cpp)
mecanumd_loop_test(realtime_test realtime_test.cpp)
# Planned motion in the loop: labels loop and motion.
add_executable(plan_tracking_test plan_tracking_test.cpp)
target_link_libraries(plan_tracking_test PRIVATE mecanumd_loop GTest::gtest GTest::gtest_main)
target_compile_definitions(plan_tracking_test PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(plan_tracking_test PRIVATE ${PROJECT_SOURCE_DIR})
# One ctest entry for the binary: gtest_discover_tests cannot pass a list of labels.
add_test(NAME plan_tracking_test COMMAND plan_tracking_test)
set_tests_properties(plan_tracking_test PROPERTIES LABELS "loop;motion")
add_dependencies(loop_tests plan_tracking_test)

# Replaces the global operator new/delete: its own binary.
mecanumd_loop_test(loop_allocation_test loop_allocation_test.cpp)
target_link_libraries(loop_allocation_test PRIVATE ${CMAKE_DL_LIBS})

mecanumd_loop_test(event_logger_test event_logger_test.cpp)
target_link_libraries(event_logger_test PRIVATE mecanumd_loop_logging)
