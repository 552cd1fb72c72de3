#pragma once
// Chassis kinematics of an omnidirectional base with m >= 3 omni/Mecanum wheels.
// Paper eq. 12 (Modern Robotics eq. 13.5) for the rows of H(0); eq. 13 for H(phi).

#include "core/kinematics/types.hpp"
#include "core/kinematics/wheel_geometry.hpp"

#include <string>
#include <vector>

namespace mecanumd {

/// Result of forward kinematics.
struct ForwardResult {
  BodyTwist twist;       ///< least-squares body twist V_b = H(0)^+ u
  WheelVector residual;  ///< u - H(0) V_b (rad/s): zero for a consistent set, slip otherwise
};

/// Immutable once built; every const method is safe to call from several
/// threads at once, allocates nothing and is real-time safe.
class ChassisKinematics {
 public:
  /// Validates the layout (see ValidateLayout) and builds H(0) and its
  /// pseudo-inverse. Throws LayoutError. Not real-time safe.
  explicit ChassisKinematics(std::vector<WheelSpec> wheels);

  [[nodiscard]] std::size_t wheel_count() const { return wheels_.size(); }
  [[nodiscard]] const std::vector<WheelSpec>& wheels() const { return wheels_; }
  [[nodiscard]] const std::string& wheel_name(WheelIndex i) const { return wheels_[i.value].name; }
  /// Per-wheel speed limits (rad/s, magnitudes) in config order.
  [[nodiscard]] const WheelVector& max_wheel_speed_rad_s() const { return limits_rad_s_; }

  /// H(0): rows h_i, columns (wz, vx, vy).
  [[nodiscard]] const HMatrix& H() const { return H0_; }
  /// F = H(0)^+ (Moore-Penrose pseudo-inverse, 3 x m).
  [[nodiscard]] const FMatrix& F() const { return F_; }
  /// H(phi) = H(0) R(phi)^T: maps a world-frame q_dot to wheel speeds (paper eq. 13).
  [[nodiscard]] HMatrix H(double phi_rad) const;

  /// Inverse kinematics u = H(0) V_b (rad/s, signed). RT-safe.
  [[nodiscard]] WheelVector Inverse(const BodyTwist& twist_B) const;
  /// Inverse kinematics for a world-frame velocity at heading phi: u = H(phi) q_dot. RT-safe.
  [[nodiscard]] WheelVector InverseWorld(const WorldTwist& twist_W, double phi_rad) const;
  /// Forward kinematics V_b = H(0)^+ u and the residual u - H(0) V_b. RT-safe.
  [[nodiscard]] ForwardResult Forward(const WheelVector& wheel_speed_rad_s) const;

 private:
  std::vector<WheelSpec> wheels_;
  HMatrix H0_;
  FMatrix F_;
  WheelVector limits_rad_s_;
};

/// The row h_i of one wheel (paper eq. 12).
[[nodiscard]] Eigen::RowVector3d WheelRow(const WheelSpec& wheel);

}  // namespace mecanumd
