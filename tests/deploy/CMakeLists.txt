# Deployment checks. Label "container": the Dockerfile built with podman and the
# image run and driven over REST and WebSocket (container_test.sh). Label
# "deploy": that and the systemd unit (systemd_unit_test.sh).
if(NOT TARGET mecanumd OR NOT TARGET mecanumd_ws_test_support OR NOT TARGET json_check)
  return()
endif()

add_executable(ws_probe ws_probe.cpp)
target_link_libraries(ws_probe PRIVATE mecanumd_ws_test_support)

add_test(NAME container_image
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container_test.sh $<TARGET_FILE:ws_probe> $<TARGET_FILE:json_check>)
# A cold run (no base image, no layer cache) makes the base image and compiles
# mecanumd inside the build: minutes, so its own timeout, well over the measured
# cold time (docs/deploy.md).
# RUN_SERIAL: the image build compiles on both cores; timing-sensitive black-box tests must not share them.
set_tests_properties(container_image PROPERTIES LABELS "container;deploy" TIMEOUT 3000 RUN_SERIAL TRUE)

add_test(NAME systemd_unit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd_unit_test.sh $<TARGET_FILE:mecanumd>)
set_tests_properties(systemd_unit PROPERTIES LABELS deploy TIMEOUT 120)
