# The control loop (core/loop); the drives are mecanumd_drive (core/drive). The loop library
# itself links no logging library: the real-time path never logs.
add_library(mecanumd_loop STATIC
  command.cpp
  names.cpp
  accel_limit.cpp
  latency_stats.cpp
  controller.cpp
  plan_tracker.cpp
  trajectory_pool.cpp
  plan_submit.cpp
  realtime.cpp
  control_loop.cpp
)
target_link_libraries(mecanumd_loop PUBLIC mecanumd_drive mecanumd_kinematics mecanumd_config mecanumd_motion Threads::Threads)

# Optional helper for the server: a thread that drains the loop's events and
# logs them with spdlog, rate-limiting overrun messages.
add_library(mecanumd_loop_logging STATIC
  event_logger.cpp
)
target_link_libraries(mecanumd_loop_logging PUBLIC mecanumd_loop spdlog::spdlog)
