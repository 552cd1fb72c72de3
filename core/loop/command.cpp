#include "core/loop/command.hpp"

namespace mecanumd {

LiveLimits LiveLimitsFromConfig(const RobotConfig& config) {
  LiveLimits limits;
  const std::size_t m = config.wheels.size() < kMaxWheels ? config.wheels.size() : kMaxWheels;
  limits.wheel_count = static_cast<std::uint8_t>(m);
  for (std::size_t i = 0; i < m; ++i) {
    limits.max_wheel_speed_rad_s[i] = config.wheels[i].max_wheel_speed_rad_s;
    // A validated config has one entry per wheel; the default covers a
    // hand-built config that left them out.
    limits.max_accel_rad_s2[i] =
        i < config.wheel_limits.size() ? config.wheel_limits[i].max_accel_rad_s2 : WheelLimits{}.max_accel_rad_s2;
  }
  limits.motion = config.limits;
  return limits;
}

}  // namespace mecanumd
