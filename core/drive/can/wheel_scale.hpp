#pragma once
// Exact unit conversion between the wheel (rad/s, rad; the loop's units) and
// the motor a drive controls (turns/s, turns; or CiA 402 device units).
//   motor_turns = wheel_rad * gear_ratio * direction / (2 pi)
// gear_ratio = motor turns per wheel turn (> 0); direction = +1 or -1 (a motor
// mounted mirrored). CiA 402 device units: velocity_units_per_turn_s (e.g. 60
// for rpm, counts/rev for increments/s), position counts_per_turn.

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace mecanumd::can {

struct WheelScale {
  double gear_ratio{1.0};
  int direction{1};
  double velocity_units_per_turn_s{1.0};  ///< CiA 402 only
  double counts_per_turn{1.0};            ///< CiA 402 only

  [[nodiscard]] double MotorTurnsPerWheelRad() const { return gear_ratio * direction / (2.0 * std::numbers::pi); }

  /// "+ 0.0" turns -0.0 (zero on a mirrored motor) into +0.0: zero is always 00 00 00 00 on the wire.
  [[nodiscard]] double WheelRadSToMotorTurnsS(double wheel_rad_s) const { return wheel_rad_s * MotorTurnsPerWheelRad() + 0.0; }
  [[nodiscard]] double MotorTurnsToWheelRad(double motor_turns) const { return motor_turns / MotorTurnsPerWheelRad(); }

  /// CiA 402 target velocity: rounded to the nearest device unit, saturated to i32.
  [[nodiscard]] std::int32_t WheelRadSToDeviceVelocity(double wheel_rad_s) const {
    const double units = std::round(WheelRadSToMotorTurnsS(wheel_rad_s) * velocity_units_per_turn_s);
    if (!(units == units)) return 0;  // NaN: the loop never sends one, but never send garbage either
    constexpr double kMax = std::numeric_limits<std::int32_t>::max();
    constexpr double kMin = std::numeric_limits<std::int32_t>::min();
    return static_cast<std::int32_t>(units > kMax ? kMax : (units < kMin ? kMin : units));
  }
  [[nodiscard]] double DeviceVelocityToWheelRadS(std::int32_t units) const {
    return MotorTurnsToWheelRad(static_cast<double>(units) / velocity_units_per_turn_s);
  }
  [[nodiscard]] double DeviceCountsToWheelRad(double counts) const { return MotorTurnsToWheelRad(counts / counts_per_turn); }
};

}  // namespace mecanumd::can
