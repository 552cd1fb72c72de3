#pragma once
// Planned motion, end to end and pure: request -> path -> time-optimal speed
// profile. Runs off the loop (allocates); the loop only reads the sampled
// Trajectory that comes out of it.

#include "core/kinematics/kinematics.hpp"
#include "core/motion/path.hpp"
#include "core/motion/speed_profile.hpp"

namespace mecanumd::motion {

struct Plan {
  Path path;
  SpeedProfile profile;
  WheelLimitSet limits;  ///< the limits planned against (already scaled)
  [[nodiscard]] double duration_s() const { return profile.duration_s(); }
};

/// Limits of a validated kinematics and accel set, scaled by `scale` in (0, 1]:
/// speed limits and acceleration limits both times `scale`.
[[nodiscard]] WheelLimitSet ScaledLimits(const WheelVector& max_speed_rad_s, const WheelVector& max_accel_rad_s2, double scale);

/// Checks speed_scale (finite, 0 < k <= 1), throws MotionError naming "speed_scale".
void ValidateSpeedScale(double speed_scale);

/// A go-to-pose request as a path: one waypoint, heading interpolated from the
/// start heading to theta_rad along the way.
[[nodiscard]] PathRequest GotoRequest(double x_m, double y_m, double theta_rad);

/// Builds the path from `start_WB` and its time-optimal profile under `limits`.
/// Throws MotionError.
[[nodiscard]] Plan MakePlan(const ChassisKinematics& kinematics, const WheelLimitSet& limits, const Pose2d& start_WB,
                            const PathRequest& request);

}  // namespace mecanumd::motion
