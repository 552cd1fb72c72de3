#pragma once
// Value types of the kinematics core. Frames: B is the chassis body frame
// (x forward, y left, z up, origin at the chassis centre); W is the world
// (odometry) frame. Units are SI; angles in radians.

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace mecanumd {

/// Most wheels a layout may have. Per-wheel vectors have this fixed capacity,
/// so nothing in the kinematics allocates per call.
inline constexpr std::size_t kMaxWheels = 8;
inline constexpr std::size_t kMinWheels = 3;

/// Signed wheel speeds (rad/s, positive = the wheel drives along +beta), one
/// per wheel in config order. Fixed capacity, stack storage, never allocates.
using WheelVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, static_cast<int>(kMaxWheels), 1>;

/// H(0): one row per wheel, columns (wz, vx, vy). Fixed capacity.
using HMatrix = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor, static_cast<int>(kMaxWheels), 3>;
/// F = H(0)^+ (3 x m), maps wheel speeds to the least-squares body twist.
using FMatrix = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, static_cast<int>(kMaxWheels)>;

/// Index of a wheel in config order. A strong type so a wheel index is never
/// confused with a count or a twist component.
struct WheelIndex {
  std::uint8_t value{0};
  constexpr bool operator==(const WheelIndex&) const = default;
};

/// Chassis twist expressed in the body frame B.
struct BodyTwist {
  double wz_rad_s{0.0};  ///< yaw rate (CCW +)
  double vx_m_s{0.0};    ///< forward velocity (Fwd +)
  double vy_m_s{0.0};    ///< lateral velocity (Left +)
  constexpr bool operator==(const BodyTwist&) const = default;

  /// The paper's V_b = (w_z, v_x, v_y).
  [[nodiscard]] Eigen::Vector3d AsVector() const { return {wz_rad_s, vx_m_s, vy_m_s}; }
  [[nodiscard]] static BodyTwist FromVector(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }
  [[nodiscard]] constexpr BodyTwist Scaled(double k) const { return {wz_rad_s * k, vx_m_s * k, vy_m_s * k}; }
};

/// Chassis velocity q_dot = (phi_dot, x_dot, y_dot) expressed in the world frame W.
struct WorldTwist {
  double wz_rad_s{0.0};  ///< yaw rate (CCW +)
  double vx_m_s{0.0};    ///< velocity along world x
  double vy_m_s{0.0};    ///< velocity along world y
  constexpr bool operator==(const WorldTwist&) const = default;
  [[nodiscard]] Eigen::Vector3d AsVector() const { return {wz_rad_s, vx_m_s, vy_m_s}; }
};

/// Pose of the chassis B in the world W (X_WB).
struct Pose2d {
  double x_m{0.0};
  double y_m{0.0};
  double theta_rad{0.0};  ///< heading, CCW + from world x
  constexpr bool operator==(const Pose2d&) const = default;
};

/// Body twist -> world velocity at heading phi (paper eq. 1 / MR eq. 13.2 inverse).
[[nodiscard]] WorldTwist BodyToWorld(const BodyTwist& twist_B, double phi_rad);
/// World velocity -> body twist at heading phi (paper eq. 2).
[[nodiscard]] BodyTwist WorldToBody(const WorldTwist& twist_W, double phi_rad);

}  // namespace mecanumd
