#pragma once
// Saturation that keeps the direction: scale the whole twist by one factor
// (never clip a single wheel, which would bend the path).

#include "core/kinematics/kinematics.hpp"

#include <optional>

namespace mecanumd {

struct SaturatedWheelSpeeds {
  WheelVector wheel_speed_rad_s;            ///< k * u: every |u_i| <= limit_i
  double scale{1.0};                        ///< k = min(1, min_i limit_i / |u_i|)
  std::optional<WheelIndex> limiting_wheel; ///< the wheel at its limit when k < 1
  /// False when an input was NaN or infinite (or a limit not > 0): then the
  /// speeds are all zero, k is 0 and limiting_wheel names the first bad wheel.
  /// A non-finite value is never passed through.
  bool valid{true};
};

/// Scales u by k = min(1, min_i limit_i / |u_i|). RT-safe.
[[nodiscard]] SaturatedWheelSpeeds DesaturateWheelSpeeds(const WheelVector& wheel_speed_rad_s,
                                                         const WheelVector& max_wheel_speed_rad_s);

struct SaturatedTwist {
  BodyTwist twist;  ///< k * V_b
  SaturatedWheelSpeeds wheels;
};

/// IK, then uniform scaling of the twist to the kinematics' own limits. RT-safe.
[[nodiscard]] SaturatedTwist SaturateTwist(const ChassisKinematics& kinematics, const BodyTwist& twist_B);

}  // namespace mecanumd
