# The drives behind the one drive seam (drive.hpp): the simulator, the
# SocketCAN backend (core/drive/can) and the factory over the kind registry.
add_library(mecanumd_drive STATIC
  sim_drive.cpp
  drive_factory.cpp
  socketcan_drive.cpp
  can/odrive_protocol.cpp
  can/cia402_protocol.cpp
  can/can_node.cpp
  can/odrive_node.cpp
  can/cia402_node.cpp
  can/can_socket.cpp
)
target_include_directories(mecanumd_drive PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mecanumd_drive PUBLIC mecanumd_kinematics mecanumd_config Threads::Threads)

# Simulated CAN drive nodes (tests and tools/mecanumd-cansim); not in mecanumd.
add_library(mecanumd_cansim STATIC
  can/sim/sim_nodes.cpp
  can/sim/sim_bus.cpp
)
target_link_libraries(mecanumd_cansim PUBLIC mecanumd_drive Threads::Threads)
