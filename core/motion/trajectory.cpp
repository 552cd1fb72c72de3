#include "core/motion/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace mecanumd::motion {

Trajectory::Trajectory(std::size_t capacity)
    : samples_(std::make_unique<TrajectorySample[]>(std::max<std::size_t>(capacity, 2))), capacity_(std::max<std::size_t>(capacity, 2)) {}

void Trajectory::Fill(const Path& path, const SpeedProfile& profile, double period_s) {
  const double duration = profile.duration_s();
  if (!(period_s > 0.0) || !std::isfinite(duration)) {
    throw MotionError("invalid_state", "", "Cannot sample a trajectory with period " + std::to_string(period_s) + " s.");
  }
  // Samples at k * period for k = 0..K, K = ceil(duration / period); the last is the end at rest.
  const auto last = static_cast<std::size_t>(std::ceil(duration / period_s - 1e-9));
  if (last + 1 > capacity_) {
    throw MotionError("plan_too_long", "",
                      "The plan lasts " + std::to_string(duration) + " s; a trajectory holds at most " +
                          std::to_string(static_cast<double>(capacity_ - 1) * period_s) + " s at the loop period. Split the path.");
  }
  const std::size_t n = profile.s.size();
  std::size_t k = 0;  // interval [s_k, s_k+1] holding t
  for (std::size_t i = 0; i <= last; ++i) {
    const double t = std::min(static_cast<double>(i) * period_s, duration);
    while (k + 2 < n && profile.t_s[k + 1] <= t) ++k;
    double s = 0.0;
    double sdot = 0.0;
    if (i == last) {
      s = path.length();
    } else {
      const double tau = t - profile.t_s[k];
      const double v0 = std::sqrt(std::max(0.0, profile.x[k]));
      const double a = profile.a[k];
      s = std::clamp(profile.s[k] + v0 * tau + 0.5 * a * tau * tau, profile.s[k], profile.s[k + 1]);
      sdot = std::sqrt(std::max(0.0, profile.x[k] + 2.0 * a * (s - profile.s[k])));
    }
    const PathPoint p = path.Eval(s);
    TrajectorySample& out = samples_[i];
    out.pose_W = Pose2d{p.q[1], p.q[2], p.q[0]};
    out.twist_W = WorldTwist{p.dq[0] * sdot, p.dq[1] * sdot, p.dq[2] * sdot};
    out.progress = path.length() > 0.0 ? s / path.length() : 1.0;
  }
  size_ = last + 1;
  period_s_ = period_s;
  duration_s_ = duration;
}

TrajectorySample Trajectory::Sample(double t_s) const {
  if (size_ == 0) return {};
  if (!(t_s > 0.0)) return samples_[0];
  const double f = t_s / period_s_;
  const auto i = static_cast<std::size_t>(f);
  if (i + 1 >= size_) return samples_[size_ - 1];
  const double w = f - static_cast<double>(i);
  const TrajectorySample& a = samples_[i];
  const TrajectorySample& b = samples_[i + 1];
  auto lerp = [w](double p, double q) { return p + w * (q - p); };
  TrajectorySample out;
  out.pose_W = Pose2d{lerp(a.pose_W.x_m, b.pose_W.x_m), lerp(a.pose_W.y_m, b.pose_W.y_m), lerp(a.pose_W.theta_rad, b.pose_W.theta_rad)};
  out.twist_W = WorldTwist{lerp(a.twist_W.wz_rad_s, b.twist_W.wz_rad_s), lerp(a.twist_W.vx_m_s, b.twist_W.vx_m_s),
                           lerp(a.twist_W.vy_m_s, b.twist_W.vy_m_s)};
  out.progress = lerp(a.progress, b.progress);
  return out;
}

}  // namespace mecanumd::motion
