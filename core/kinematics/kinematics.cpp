#include "core/kinematics/kinematics.hpp"

#include <Eigen/LU>  // MatrixBase::inverse() is defined here, not in Core

#include <cmath>

namespace mecanumd {

Eigen::RowVector3d WheelRow(const WheelSpec& w) {
  // Paper eq. 12: h_i = 1/(r_i cos gamma_i) [x sin(b+g) - y cos(b+g), cos(b+g), sin(b+g)].
  const double bg = w.beta_rad + w.gamma_rad;
  const double k = 1.0 / (w.radius_m * std::cos(w.gamma_rad));
  return k * Eigen::RowVector3d(w.x_m * std::sin(bg) - w.y_m * std::cos(bg), std::cos(bg), std::sin(bg));
}

ChassisKinematics::ChassisKinematics(std::vector<WheelSpec> wheels) : wheels_(std::move(wheels)) {
  ValidateLayout(wheels_);
  const auto m = static_cast<Eigen::Index>(wheels_.size());
  H0_.resize(m, 3);
  limits_rad_s_.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    H0_.row(i) = WheelRow(wheels_[static_cast<std::size_t>(i)]);
    limits_rad_s_[i] = wheels_[static_cast<std::size_t>(i)].max_wheel_speed_rad_s;
  }
  // Rank 3 is checked by ValidateLayout, so H^T H is invertible and
  // F = (H^T H)^-1 H^T is the pseudo-inverse.
  const Eigen::Matrix3d HtH = H0_.transpose() * H0_;
  F_ = HtH.inverse() * H0_.transpose();
}

HMatrix ChassisKinematics::H(double phi_rad) const {
  // q_dot = (phi_dot, x_dot, y_dot) in W; V_b = R(phi)^T q_dot with R the
  // rotation about z acting on (x, y) and leaving phi_dot alone.
  const double c = std::cos(phi_rad);
  const double s = std::sin(phi_rad);
  Eigen::Matrix3d Rt;
  Rt << 1, 0, 0,
        0, c, s,
        0, -s, c;
  HMatrix Hphi = H0_ * Rt;
  return Hphi;
}

WheelVector ChassisKinematics::Inverse(const BodyTwist& twist_B) const {
  WheelVector u = H0_ * twist_B.AsVector();
  return u;
}

WheelVector ChassisKinematics::InverseWorld(const WorldTwist& twist_W, double phi_rad) const {
  return Inverse(WorldToBody(twist_W, phi_rad));
}

ForwardResult ChassisKinematics::Forward(const WheelVector& u) const {
  ForwardResult r;
  const Eigen::Vector3d v = F_ * u;
  r.twist = BodyTwist::FromVector(v);
  r.residual = u - H0_ * v;
  return r;
}

}  // namespace mecanumd
