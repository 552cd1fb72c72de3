# VDA 5050 over MQTT (label "fleet"): node's test runner plays master control
# against a real mosquitto (Debian) started on a free loopback port and the
# real mecanumd binary on the simulated drive; every published message is
# checked against the official JSON schemas (tests/fleet/schemas) with ajv.
# Needs node, mosquitto, mosquitto-clients and tests/fleet/node_modules
# (scripts/install-deps.sh installs them); a missing one fails, never skips.
if(NOT TARGET mecanumd)
  return()
endif()

add_executable(fleet_broker_url_test broker_url_test.cpp)
target_link_libraries(fleet_broker_url_test PRIVATE mecanumd_fleet_server GTest::gtest_main)
gtest_discover_tests(fleet_broker_url_test TEST_PREFIX "fleet." PROPERTIES LABELS fleet)

find_program(MECANUMD_NODE node)
foreach(suite order fleet20)
  if(MECANUMD_NODE)
    add_test(NAME fleet_${suite}
      COMMAND ${MECANUMD_NODE} --test --test-reporter=spec --test-concurrency=1 ${CMAKE_CURRENT_SOURCE_DIR}/${suite}.test.mjs)
  else()
    add_test(NAME fleet_${suite}
      COMMAND sh -c "echo 'node is not installed: run scripts/install-deps.sh' >&2; exit 1")
  endif()
  set_tests_properties(fleet_${suite} PROPERTIES
    LABELS fleet
    TIMEOUT 240
    # Many robots and a broker at once are as much as two cores carry.
    RESOURCE_LOCK fleet_robots
    ENVIRONMENT "MECANUMD_BINARY=$<TARGET_FILE:mecanumd>;MECANUMD_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
set_tests_properties(fleet_fleet20 PROPERTIES LABELS "fleet;slow")
