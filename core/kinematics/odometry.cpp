#include "core/kinematics/odometry.hpp"

#include <cmath>
#include <numbers>

namespace mecanumd {

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

Pose2d IntegrateTwist(const Pose2d& p, const BodyTwist& t, double dt) {
  const double dphi = t.wz_rad_s * dt;
  double dx_b = 0.0;
  double dy_b = 0.0;
  if (std::abs(dphi) < 1e-9) {
    // Second-order series of the expressions below, exact to rounding here.
    dx_b = (t.vx_m_s - 0.5 * t.vy_m_s * dphi) * dt;
    dy_b = (t.vy_m_s + 0.5 * t.vx_m_s * dphi) * dt;
  } else {
    const double s = std::sin(dphi);
    const double c = std::cos(dphi);
    dx_b = (t.vx_m_s * s + t.vy_m_s * (c - 1.0)) / t.wz_rad_s;
    dy_b = (t.vy_m_s * s + t.vx_m_s * (1.0 - c)) / t.wz_rad_s;
  }
  const double cs = std::cos(p.theta_rad);
  const double sn = std::sin(p.theta_rad);
  return {p.x_m + cs * dx_b - sn * dy_b, p.y_m + sn * dx_b + cs * dy_b, WrapAngle(p.theta_rad + dphi)};
}

const Pose2d& Odometry::Update(const BodyTwist& twist_B, double dt_s, std::optional<double> heading_rad) {
  if (!heading_rad) {
    pose_WB_ = IntegrateTwist(pose_WB_, twist_B, dt_s);
    return pose_WB_;
  }
  // The arc starts at the pose's heading: the previous gyro heading after a
  // gyro update, the reset heading before the first one (as WPILib's Odometry,
  // whose previous angle starts at the initial pose), the integrated heading
  // after an update without gyro. Measuring the turn from anything else would
  // start the arc at one heading and the turn at another.
  BodyTwist t = twist_B;
  t.wz_rad_s = dt_s > 0.0 ? WrapAngle(*heading_rad - pose_WB_.theta_rad) / dt_s : 0.0;
  pose_WB_ = IntegrateTwist(pose_WB_, t, dt_s);
  pose_WB_.theta_rad = WrapAngle(*heading_rad);
  return pose_WB_;
}

}  // namespace mecanumd
