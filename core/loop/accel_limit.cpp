#include "core/loop/accel_limit.hpp"

#include <cmath>

namespace mecanumd {

AccelLimitedWheelSpeeds LimitWheelAcceleration(const WheelVector& previous, const WheelVector& target,
                                               const WheelVector& max_step_rad_s) {
  AccelLimitedWheelSpeeds out;
  for (Eigen::Index i = 0; i < target.size(); ++i) {
    if (!std::isfinite(previous[i]) || !std::isfinite(target[i]) || !std::isfinite(max_step_rad_s[i]) || max_step_rad_s[i] < 0.0) {
      out.valid = false;
      out.scale = 0.0;
      out.limiting_wheel = WheelIndex{static_cast<std::uint8_t>(i)};
      out.wheel_speed_rad_s = WheelVector::Zero(target.size());
      return out;
    }
  }
  double s = 1.0;
  for (Eigen::Index i = 0; i < target.size(); ++i) {
    const double change = std::abs(target[i] - previous[i]);
    if (change > max_step_rad_s[i]) {
      const double si = max_step_rad_s[i] / change;
      if (si < s) {
        s = si;
        out.limiting_wheel = WheelIndex{static_cast<std::uint8_t>(i)};
      }
    }
  }
  out.scale = s;
  if (!out.limiting_wheel) {
    out.wheel_speed_rad_s = target;  // exact landing, no rounding residue
  } else {
    out.wheel_speed_rad_s = previous + s * (target - previous);
  }
  return out;
}

}  // namespace mecanumd
