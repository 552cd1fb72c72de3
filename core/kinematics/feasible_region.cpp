#include "core/kinematics/feasible_region.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mecanumd {

MaxTwistResult MaxTwistAlong(const ChassisKinematics& kin, const BodyTwist& d) {
  const Eigen::Vector3d dv = d.AsVector();
  if (!dv.allFinite()) throw std::invalid_argument("direction: every component must be a finite number");
  if (dv.norm() == 0.0) throw std::invalid_argument("direction: must be non-zero");
  const WheelVector u = kin.Inverse(d);
  const WheelVector& limit = kin.max_wheel_speed_rad_s();
  MaxTwistResult r;
  r.scale = INFINITY;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    if (u[i] != 0.0) r.scale = std::min(r.scale, limit[i] / std::abs(u[i]));
  }
  // Rank 3 means a non-zero direction turns at least one wheel, so scale is finite.
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    if (u[i] != 0.0 && std::abs(std::abs(u[i]) * r.scale - limit[i]) <= 1e-9 * limit[i]) {
      r.limiting_wheels.push_back(WheelIndex{static_cast<std::uint8_t>(i)});
    }
  }
  r.twist = d.Scaled(r.scale);
  return r;
}

std::vector<PlanarVelocity> FeasibleRegion(const ChassisKinematics& kin, double wz) {
  if (!std::isfinite(wz)) throw std::invalid_argument("wz: must be a finite number");
  // Each wheel gives two half-planes a.v <= b with a = (h_i1, h_i2):
  //   +a.v <= L_i - h_i0 wz   and   -a.v <= L_i + h_i0 wz.
  struct HalfPlane { double ax, ay, b; };
  std::vector<HalfPlane> hp;
  const HMatrix& H = kin.H();
  const WheelVector& L = kin.max_wheel_speed_rad_s();
  for (Eigen::Index i = 0; i < H.rows(); ++i) {
    if (std::abs(H(i, 0) * wz) > L[i]) return {};  // the yaw rate alone saturates wheel i
    hp.push_back({H(i, 1), H(i, 2), L[i] - H(i, 0) * wz});
    hp.push_back({-H(i, 1), -H(i, 2), L[i] + H(i, 0) * wz});
  }
  const double scale = L.maxCoeff();
  auto feasible = [&](double x, double y) {
    return std::all_of(hp.begin(), hp.end(), [&](const HalfPlane& h) {
      return h.ax * x + h.ay * y <= h.b + 1e-9 * scale;
    });
  };
  // Vertices are intersections of two boundary lines that satisfy every
  // constraint: with at most 2 * kMaxWheels lines this exhaustive search is tiny.
  std::vector<PlanarVelocity> pts;
  for (std::size_t a = 0; a < hp.size(); ++a) {
    for (std::size_t b = a + 1; b < hp.size(); ++b) {
      const double det = hp[a].ax * hp[b].ay - hp[a].ay * hp[b].ax;
      if (std::abs(det) < 1e-12) continue;
      const double x = (hp[a].b * hp[b].ay - hp[a].ay * hp[b].b) / det;
      const double y = (hp[a].ax * hp[b].b - hp[a].b * hp[b].ax) / det;
      if (!feasible(x, y)) continue;
      const bool dup = std::any_of(pts.begin(), pts.end(), [&](const PlanarVelocity& p) {
        return std::hypot(p.vx_m_s - x, p.vy_m_s - y) < 1e-9 * std::max(1.0, std::hypot(x, y));
      });
      if (!dup) pts.push_back({x, y});
    }
  }
  if (pts.size() < 3) return pts;  // degenerate (a point or a segment at the yaw-rate limit)
  double cx = 0, cy = 0;
  for (const auto& p : pts) { cx += p.vx_m_s; cy += p.vy_m_s; }
  cx /= static_cast<double>(pts.size());
  cy /= static_cast<double>(pts.size());
  std::sort(pts.begin(), pts.end(), [&](const PlanarVelocity& p, const PlanarVelocity& q) {
    return std::atan2(p.vy_m_s - cy, p.vx_m_s - cx) < std::atan2(q.vy_m_s - cy, q.vx_m_s - cx);
  });
  return pts;
}

}  // namespace mecanumd
