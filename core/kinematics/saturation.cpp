#include "core/kinematics/saturation.hpp"

#include <cmath>

namespace mecanumd {

SaturatedWheelSpeeds DesaturateWheelSpeeds(const WheelVector& u, const WheelVector& limits) {
  SaturatedWheelSpeeds out;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    if (!std::isfinite(u[i]) || !std::isfinite(limits[i]) || !(limits[i] > 0.0)) {
      out.valid = false;
      out.scale = 0.0;
      out.limiting_wheel = WheelIndex{static_cast<std::uint8_t>(i)};
      out.wheel_speed_rad_s = WheelVector::Zero(u.size());
      return out;
    }
  }
  double k = 1.0;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double mag = std::abs(u[i]);
    if (mag > limits[i]) {
      const double ki = limits[i] / mag;
      if (ki < k) {
        k = ki;
        out.limiting_wheel = WheelIndex{static_cast<std::uint8_t>(i)};
      }
    }
  }
  out.scale = k;
  out.wheel_speed_rad_s = u * k;
  if (out.limiting_wheel) {
    // Put the binding wheel exactly on its limit despite rounding.
    const auto b = out.limiting_wheel->value;
    out.wheel_speed_rad_s[b] = std::copysign(limits[b], u[b]);
  }
  return out;
}

SaturatedTwist SaturateTwist(const ChassisKinematics& kin, const BodyTwist& twist_B) {
  SaturatedTwist out;
  out.wheels = DesaturateWheelSpeeds(kin.Inverse(twist_B), kin.max_wheel_speed_rad_s());
  out.twist = twist_B.Scaled(out.wheels.scale);
  return out;
}

}  // namespace mecanumd
