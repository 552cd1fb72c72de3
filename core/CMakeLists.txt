# The robot: pure kinematics, config, the control loop and the drives.

add_library(mecanumd_kinematics STATIC
  kinematics/types.cpp
  kinematics/wheel_geometry.cpp
  kinematics/kinematics.cpp
  kinematics/saturation.cpp
  kinematics/feasible_region.cpp
  kinematics/odometry.cpp
)
target_include_directories(mecanumd_kinematics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mecanumd_kinematics PUBLIC Eigen3::Eigen)

add_library(mecanumd_config STATIC
  config/config_json.cpp
)
target_link_libraries(mecanumd_config PUBLIC mecanumd_kinematics nlohmann_json::nlohmann_json)

# Planned motion (goto, path): path construction and the time-optimal speed
# profile. Pure maths like the kinematics; the loop only samples its output.
add_library(mecanumd_motion STATIC
  motion/path.cpp
  motion/speed_profile.cpp
  motion/trajectory.cpp
  motion/planner.cpp
)
target_link_libraries(mecanumd_motion PUBLIC mecanumd_kinematics)

# The drives (core/drive) and the control loop (core/loop).
add_subdirectory(drive)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/loop/CMakeLists.txt)
  add_subdirectory(loop)
endif()

# VDA 5050 messages, the order state machine and the published messages (pure).
add_library(mecanumd_fleet STATIC
  fleet/vda_messages.cpp
  fleet/order_machine.cpp
  fleet/vda_json.cpp
)
target_link_libraries(mecanumd_fleet PUBLIC mecanumd_kinematics mecanumd_config nlohmann_json::nlohmann_json)
