#pragma once
// Acceleration limiting that keeps the direction: the change of the whole
// wheel-speed vector in one cycle is scaled by ONE common factor, so every
// wheel stays within its own step and the wheel speeds (hence, through the
// linear FK, the twist) move along a straight line towards the target.

#include "core/kinematics/types.hpp"

#include <optional>

namespace mecanumd {

struct AccelLimitedWheelSpeeds {
  WheelVector wheel_speed_rad_s;            ///< previous + s (target - previous)
  double scale{1.0};                        ///< s = min(1, min_i max_step_i / |target_i - previous_i|)
  std::optional<WheelIndex> limiting_wheel; ///< the wheel at its step limit when s < 1
  /// False when an input was NaN or infinite (or a step negative): then the
  /// result is all zero, s is 0 and limiting_wheel names the first bad wheel.
  /// A non-finite value is never passed through.
  bool valid{true};
};

/// One cycle of the ramp from `previous` towards `target` (both rad/s,
/// signed, same size), each wheel allowed to change by at most
/// `max_step_rad_s[i]` (= its acceleration limit times dt; >= 0). When the
/// target is within reach it is returned exactly. RT-safe.
[[nodiscard]] AccelLimitedWheelSpeeds LimitWheelAcceleration(const WheelVector& previous, const WheelVector& target,
                                                             const WheelVector& max_step_rad_s);

}  // namespace mecanumd
