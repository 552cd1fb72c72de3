include(GoogleTest)
# Each area of the tree has its own tests folder mirroring it.
foreach(dir core/kinematics core/config core/motion core/loop core/drive core/fleet server/support server/edge server/http server/rest server/ws server/motion cli web fleet deploy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
