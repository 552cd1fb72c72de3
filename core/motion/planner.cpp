#include "core/motion/planner.hpp"

#include <cmath>
#include <cstdio>

namespace mecanumd::motion {

WheelLimitSet ScaledLimits(const WheelVector& max_speed_rad_s, const WheelVector& max_accel_rad_s2, double scale) {
  return WheelLimitSet{max_speed_rad_s * scale, max_accel_rad_s2 * scale};
}

void ValidateSpeedScale(double speed_scale) {
  if (!std::isfinite(speed_scale) || !(speed_scale > 0.0) || speed_scale > 1.0) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.6g", speed_scale);
    throw MotionError("out_of_range", "speed_scale", std::string("speed_scale must be > 0 and <= 1, got ") + buf + ".");
  }
}

PathRequest GotoRequest(double x_m, double y_m, double theta_rad) {
  PathRequest r;
  r.waypoints.push_back(Waypoint{x_m, y_m, theta_rad});
  r.heading = HeadingMode::kWaypoints;
  return r;
}

Plan MakePlan(const ChassisKinematics& kinematics, const WheelLimitSet& limits, const Pose2d& start_WB,
              const PathRequest& request) {
  Plan plan{Path::Build(start_WB, request), {}, limits};
  plan.profile = PlanSpeedProfile(kinematics, plan.path, limits);
  return plan;
}

}  // namespace mecanumd::motion
