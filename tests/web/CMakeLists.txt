# Browser tests of the dashboard (label "web"): node's test runner drives
# Debian's chromium through playwright-core against the real mecanumd binary.
# Needs node, /usr/bin/chromium and tests/web/node_modules (scripts/install-deps.sh
# installs all three); a missing one fails the tests with that message, it never
# skips them.
if(NOT TARGET mecanumd)
  return()
endif()

find_program(MECANUMD_NODE node)
set(web_artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
foreach(suite dashboard wheelcheck edge goto fleet)
  if(MECANUMD_NODE)
    add_test(NAME web_${suite}
      COMMAND ${MECANUMD_NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/${suite}.test.mjs)
  else()
    add_test(NAME web_${suite}
      COMMAND sh -c "echo 'node is not installed: run scripts/install-deps.sh' >&2; exit 1")
  endif()
  set_tests_properties(web_${suite} PROPERTIES
    LABELS web
    TIMEOUT 240
    # Chromium and the servers of two suites at once are as much as two cores carry.
    RESOURCE_LOCK web_browser
    ENVIRONMENT "MECANUMD_BINARY=$<TARGET_FILE:mecanumd>;MECANUMD_SOURCE_DIR=${PROJECT_SOURCE_DIR};WEB_ARTIFACTS_DIR=${web_artifacts}")
endforeach()
