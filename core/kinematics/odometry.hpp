#pragma once
// Dead reckoning with the exact SE(2) exponential (Modern Robotics 13.4).

#include "core/kinematics/types.hpp"

#include <optional>

namespace mecanumd {

/// Pose after holding a constant body twist for dt from `pose_WB` (MR eq. 13.35-13.36).
/// A constant-twist arc lands exactly on the circle. RT-safe.
[[nodiscard]] Pose2d IntegrateTwist(const Pose2d& pose_WB, const BodyTwist& twist_B, double dt_s);

/// Wraps an angle to (-pi, pi].
[[nodiscard]] double WrapAngle(double angle_rad);

/// Pose estimate fed once per cycle. Not thread-safe (owned by the loop). RT-safe.
class Odometry {
 public:
  explicit Odometry(Pose2d initial_WB = {}) : pose_WB_(initial_WB) {}

  /// Integrates the measured body twist over dt. With `heading_rad` (a gyro),
  /// the heading change comes from the gyro, measured from the current pose
  /// heading, and the final heading equals it (as WPILib's Odometry::Update
  /// does); the twist's wz is then ignored.
  const Pose2d& Update(const BodyTwist& twist_B, double dt_s, std::optional<double> heading_rad = std::nullopt);

  void Reset(const Pose2d& pose_WB) { pose_WB_ = pose_WB; }
  [[nodiscard]] const Pose2d& pose() const { return pose_WB_; }

 private:
  Pose2d pose_WB_;
};

}  // namespace mecanumd
