include(GoogleTest)
# The REST suite appends every exchange here; tests/contract validates it against server/openapi.json.
set(MECANUMD_CONTRACT_LOG ${CMAKE_BINARY_DIR}/contract/rest_exchanges.jsonl)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/contract)
# Each area of the tree has its own tests folder mirroring it.
foreach(dir core/kinematics core/config core/motion core/loop core/drive core/fleet server/support server/edge server/http server/rest server/ws server/motion cli web contract fleet deploy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
