# mecanum-kin: the kinematics from a config file, on the command line.
# The library holds everything but main(), so tests could link it.
add_library(mecanumd_cli STATIC
  cli_options.cpp
  commands.cpp
  human_output.cpp
)
target_include_directories(mecanumd_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mecanumd_cli PUBLIC mecanumd_kinematics mecanumd_config nlohmann_json::nlohmann_json)

add_executable(mecanum-kin mecanum_kin.cpp)
target_link_libraries(mecanum-kin PRIVATE mecanumd_cli)

# mecanumd-cansim: simulated CAN drives on a real interface (vcan0), for the
# SocketCAN backend without hardware (docs/socketcan.md).
if(TARGET mecanumd_cansim)
  add_executable(mecanumd-cansim mecanumd_cansim.cpp)
  target_link_libraries(mecanumd-cansim PRIVATE mecanumd_cansim)
endif()
