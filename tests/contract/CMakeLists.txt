# Contract checks (label "contract"): the OpenAPI document against a real
# linter and the project's own rules, every reply of the REST suite against the
# document, and /metrics against promtool. Needs node and tests/contract/node_modules
# (scripts/fetch-web-deps.sh), and promtool (Debian prometheus; the metrics
# check reports itself skipped without it).
set(contract_spec ${PROJECT_SOURCE_DIR}/server/openapi.json)
find_program(MECANUMD_CONTRACT_NODE node)
if(MECANUMD_CONTRACT_NODE)
  set(contract_node ${MECANUMD_CONTRACT_NODE})
else()
  set(contract_node sh -c "echo 'node is not installed: run scripts/install-deps.sh' >&2; exit 1" --)
endif()
set(contract_modules ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)

add_test(NAME contract_lint_openapi
  COMMAND ${contract_node} ${contract_modules}/@redocly/cli/bin/cli.js lint
          --config ${CMAKE_CURRENT_SOURCE_DIR}/redocly.yaml ${contract_spec})
add_test(NAME contract_spec_rules COMMAND ${contract_node} ${CMAKE_CURRENT_SOURCE_DIR}/check_spec.mjs ${contract_spec})
# The validator itself: known-bad exchanges are reported, conforming ones pass.
add_test(NAME contract_validator_selftest
  COMMAND ${contract_node} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/validator.test.mjs)
set_tests_properties(contract_lint_openapi contract_spec_rules contract_validator_selftest PROPERTIES
  LABELS contract TIMEOUT 60
  ENVIRONMENT "REDOCLY_TELEMETRY=off;REDOCLY_SUPPRESS_UPDATE_NOTICE=true;NO_UPDATE_NOTIFIER=1")

if(NOT TARGET mecanumd)
  return()
endif()

# Every reply the REST suite gets (tests/server/rest, MECANUMD_CONTRACT_LOG set
# there) is validated after the suite: the log is emptied first (fixture setup)
# and checked last (fixture cleanup), also when only some REST tests run.
add_test(NAME contract_exchange_log_reset
  COMMAND ${CMAKE_COMMAND} -E rm -f ${MECANUMD_CONTRACT_LOG})
add_test(NAME contract_validate_responses
  COMMAND ${contract_node} ${CMAKE_CURRENT_SOURCE_DIR}/validate_responses.mjs --spec ${contract_spec} --log ${MECANUMD_CONTRACT_LOG})
set_tests_properties(contract_exchange_log_reset PROPERTIES LABELS "rest;contract" FIXTURES_SETUP rest_exchanges)
set_tests_properties(contract_validate_responses PROPERTIES LABELS "rest;contract" TIMEOUT 120 FIXTURES_CLEANUP rest_exchanges)

add_test(NAME contract_metrics_promtool
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/promtool_metrics.sh $<TARGET_FILE:mecanumd>)
set_tests_properties(contract_metrics_promtool PROPERTIES LABELS "rest;contract" TIMEOUT 60 SKIP_RETURN_CODE 77)
