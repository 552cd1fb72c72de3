#include "core/motion/speed_profile.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace mecanumd::motion {
namespace {

// |a u + b x| <= amax for one wheel at one grid point.
struct AccelRow {
  double a{0.0};
  double b{0.0};
  double amax{0.0};
};

struct Stage {
  double x_max{0.0};
  double x_mid_max{0.0};  // speed cap at the interval's midpoint, where x = x_k + d a_k
  std::array<AccelRow, 2 * kMaxWheels> rows{};  // both sides of a junction
  std::size_t row_count{0};
};

// g0 u + g1 x <= h
struct HalfPlane {
  double g0, g1, h;
};

constexpr std::size_t kMaxHalfPlanes = 4 * kMaxWheels + 5;  // two rows per wheel, both signs, plus five bounds

// Exact 2-variable LP by vertex enumeration: maximise c0 u + c1 x. The
// feasible set here is always bounded (x in [0, x_max], u bounded through
// the next stage's set), so the optimum is at a vertex. Returns false when
// no vertex is feasible.
bool SolveLp2(const HalfPlane* planes, std::size_t n, double c0, double c1, double& u_out, double& x_out) {
  double best = -std::numeric_limits<double>::infinity();
  bool found = false;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double det = planes[i].g0 * planes[j].g1 - planes[i].g1 * planes[j].g0;
      const double scale = std::abs(planes[i].g0 * planes[j].g1) + std::abs(planes[i].g1 * planes[j].g0);
      if (std::abs(det) <= 1e-14 * scale || scale == 0.0) continue;
      const double u = (planes[i].h * planes[j].g1 - planes[i].g1 * planes[j].h) / det;
      const double x = (planes[i].g0 * planes[j].h - planes[i].h * planes[j].g0) / det;
      bool ok = true;
      for (std::size_t k = 0; k < n && ok; ++k) {
        const double lhs = planes[k].g0 * u + planes[k].g1 * x;
        const double tol = 1e-9 * (1.0 + std::abs(planes[k].h) + std::abs(planes[k].g0 * u) + std::abs(planes[k].g1 * x));
        ok = lhs <= planes[k].h + tol;
      }
      if (!ok) continue;
      const double value = c0 * u + c1 * x;
      if (value > best) {
        best = value;
        u_out = u;
        x_out = x;
        found = true;
      }
    }
  }
  return found;
}

std::vector<double> MakeGrid(const Path& path, double step) {
  const double length = path.length();
  if (step <= 0.0) step = std::clamp(length / 400.0, 1e-4, 0.01);
  const auto& bp = path.breakpoints();
  auto count = [&](double st) {
    std::size_t c = 1;
    for (std::size_t k = 0; k + 1 < bp.size(); ++k) c += std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil((bp[k + 1] - bp[k]) / st)));
    return c;
  };
  while (count(step) > kMaxGridPoints) step *= 1.25;
  std::vector<double> grid{bp.front()};
  for (std::size_t k = 0; k + 1 < bp.size(); ++k) {
    const double len = bp[k + 1] - bp[k];
    const auto pieces = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(len / step)));
    for (std::size_t j = 1; j <= pieces; ++j) grid.push_back(j == pieces ? bp[k + 1] : bp[k] + len * static_cast<double>(j) / static_cast<double>(pieces));
  }
  return grid;
}

bool IsStopPoint(const Path& path, double s) {
  for (double p : path.stop_points()) {
    if (std::abs(p - s) < 1e-9) return true;
  }
  return false;
}

}  // namespace

void WheelRows(const ChassisKinematics& kinematics, const PathPoint& p, WheelVector& h_dq, WheelVector& d_h_dq) {
  // H(phi) = H(0) R(phi)^T; d/ds (H q') = H(0) (dR^T/dphi phi' q' + R^T q'').
  const double c = std::cos(p.q[0]);
  const double s = std::sin(p.q[0]);
  Eigen::Matrix3d Rt;
  Rt << 1, 0, 0, 0, c, s, 0, -s, c;
  Eigen::Matrix3d dRt;
  dRt << 0, 0, 0, 0, -s, c, 0, -c, -s;
  const Eigen::Vector3d body_dq = Rt * p.dq;
  const Eigen::Vector3d body_ddq = dRt * p.dq * p.dq[0] + Rt * p.ddq;
  h_dq = kinematics.H() * body_dq;
  d_h_dq = kinematics.H() * body_ddq;
}

SpeedProfile PlanSpeedProfile(const ChassisKinematics& kinematics, const Path& path, const WheelLimitSet& limits,
                              double grid_step) {
  const auto m = static_cast<Eigen::Index>(kinematics.wheel_count());
  SpeedProfile out;
  out.s = MakeGrid(path, grid_step);
  const std::size_t N = out.s.size() - 1;

  // Constraints of every stage.
  std::vector<Stage> stages(N + 1);
  WheelVector hq(m), dhq(m);
  // Stage k holds a_k on [s_k, s_k+1]. Its rows bound du/dt at both ends of
  // the interval: at s_k (x_k, a_k) and at s_k+1, where x_k+1 = x_k + 2 d a_k,
  // so |A' a + B' (x + 2 d a)| <= amax is still linear in (a, x). Checking
  // both ends keeps the samples in between within the limits (the plain
  // collocation scheme checks only s_k and overshoots where q'' varies fast).
  // At a junction the start uses the piece to the right, the end the piece
  // to the left, so a jump of q'' is seen from the interval it belongs to.
  std::vector<PathPoint> right(N + 1), left(N + 1);
  for (std::size_t k = 0; k <= N; ++k) {
    right[k] = path.Eval(out.s[k], false);
    left[k] = path.Eval(out.s[k], true);
  }
  for (std::size_t k = 0; k <= N; ++k) {
    Stage& st = stages[k];
    st.x_max = std::numeric_limits<double>::infinity();
    for (int side = 0; side < 2; ++side) {
      WheelRows(kinematics, side == 0 ? right[k] : left[k], hq, dhq);
      for (Eigen::Index i = 0; i < m; ++i) {
        if (std::abs(hq[i]) > 1e-12) st.x_max = std::min(st.x_max, std::pow(limits.max_speed_rad_s[i] / std::abs(hq[i]), 2));
      }
    }
    if (k < N) {
      // The speed cap curve bends between grid points: check the midpoint too.
      WheelRows(kinematics, path.Eval(0.5 * (out.s[k] + out.s[k + 1])), hq, dhq);
      st.x_mid_max = 1e6;
      for (Eigen::Index i = 0; i < m; ++i) {
        if (std::abs(hq[i]) > 1e-12) st.x_mid_max = std::min(st.x_mid_max, std::pow(limits.max_speed_rad_s[i] / std::abs(hq[i]), 2));
      }
      WheelRows(kinematics, right[k], hq, dhq);
      for (Eigen::Index i = 0; i < m; ++i) st.rows[st.row_count++] = AccelRow{hq[i], dhq[i], limits.max_accel_rad_s2[i]};
      const double two_d = 2.0 * (out.s[k + 1] - out.s[k]);
      WheelRows(kinematics, left[k + 1], hq, dhq);
      for (Eigen::Index i = 0; i < m; ++i) {
        st.rows[st.row_count++] = AccelRow{hq[i] + two_d * dhq[i], dhq[i], limits.max_accel_rad_s2[i]};
      }
    }
    if (!std::isfinite(st.x_max)) st.x_max = 1e6;  // q' = 0 cannot happen on a built path; stay bounded anyway
    if (k == 0 || k == N || IsStopPoint(path, out.s[k])) st.x_max = 0.0;
  }

  // Backward pass: controllable sets K_k = [lo, hi].
  std::vector<double> lo(N + 1, 0.0), hi(N + 1, 0.0);
  std::array<HalfPlane, kMaxHalfPlanes> planes{};
  auto build = [&](std::size_t k, double next_lo, double next_hi) {
    const Stage& st = stages[k];
    const double two_d = 2.0 * (out.s[k + 1] - out.s[k]);
    std::size_t n = 0;
    for (std::size_t r = 0; r < st.row_count; ++r) {
      planes[n++] = HalfPlane{st.rows[r].a, st.rows[r].b, st.rows[r].amax};
      planes[n++] = HalfPlane{-st.rows[r].a, -st.rows[r].b, st.rows[r].amax};
    }
    planes[n++] = HalfPlane{0.0, 1.0, st.x_max};
    planes[n++] = HalfPlane{0.5 * two_d, 1.0, st.x_mid_max};
    planes[n++] = HalfPlane{0.0, -1.0, 0.0};
    planes[n++] = HalfPlane{two_d, 1.0, next_hi};
    planes[n++] = HalfPlane{-two_d, -1.0, -next_lo};
    return n;
  };
  for (std::size_t k = N; k-- > 0;) {
    const std::size_t n = build(k, lo[k + 1], hi[k + 1]);
    double u = 0.0, x = 0.0;
    if (!SolveLp2(planes.data(), n, 0.0, 1.0, u, x)) {
      throw MotionError("infeasible", "", "No speed profile can stop at the end of the path within the wheel limits (s = " +
                                              std::to_string(out.s[k]) + ").");
    }
    hi[k] = std::max(0.0, x);
    if (!SolveLp2(planes.data(), n, 0.0, -1.0, u, x)) x = 0.0;
    lo[k] = std::clamp(x, 0.0, hi[k]);
  }
  if (lo[0] > 0.0) throw MotionError("infeasible", "", "The path cannot be started from rest within the wheel limits.");

  // Forward pass: greedy, largest acceleration keeping the next state controllable.
  out.x.assign(N + 1, 0.0);
  out.a.assign(N + 1, 0.0);
  for (std::size_t k = 0; k < N; ++k) {
    const Stage& st = stages[k];
    const double xk = out.x[k];
    const double two_d = 2.0 * (out.s[k + 1] - out.s[k]);
    double a_hi = (hi[k + 1] - xk) / two_d;
    double a_lo = (lo[k + 1] - xk) / two_d;
    a_hi = std::min(a_hi, (st.x_mid_max - xk) / (0.5 * two_d));
    for (std::size_t r = 0; r < st.row_count; ++r) {
      const AccelRow& row = st.rows[r];
      if (std::abs(row.a) < 1e-12) continue;
      const double e1 = (row.amax - row.b * xk) / row.a;
      const double e2 = (-row.amax - row.b * xk) / row.a;
      a_hi = std::min(a_hi, std::max(e1, e2));
      a_lo = std::max(a_lo, std::min(e1, e2));
    }
    // Round-off can leave a_hi a hair below a_lo; stay inside the next set.
    const double a = std::max(a_hi, a_lo);
    out.x[k + 1] = std::clamp(xk + two_d * a, lo[k + 1], hi[k + 1]);
    out.a[k] = (out.x[k + 1] - xk) / two_d;
  }
  out.x[N] = 0.0;
  out.a[N - 1] = (out.x[N] - out.x[N - 1]) / (2.0 * (out.s[N] - out.s[N - 1]));

  // Time at each grid point (constant s_ddot per interval).
  out.t_s.assign(N + 1, 0.0);
  for (std::size_t k = 0; k < N; ++k) {
    const double v0 = std::sqrt(std::max(0.0, out.x[k]));
    const double v1 = std::sqrt(std::max(0.0, out.x[k + 1]));
    if (v0 + v1 <= 0.0) throw MotionError("infeasible", "", "The speed profile stalls at s = " + std::to_string(out.s[k]) + ".");
    out.t_s[k + 1] = out.t_s[k] + 2.0 * (out.s[k + 1] - out.s[k]) / (v0 + v1);
  }

  // What limits each point (for the dashboard).
  out.limiting_wheel.assign(N + 1, -1);
  out.limiting_kind.assign(N + 1, LimitKind::kNone);
  out.limit_ratio.assign(N + 1, 0.0);
  for (std::size_t k = 0; k <= N; ++k) {
    if (stages[k].x_max == 0.0) {
      out.limiting_kind[k] = LimitKind::kStop;
      continue;
    }
    WheelRows(kinematics, right[k], hq, dhq);
    const double sdot = std::sqrt(std::max(0.0, out.x[k]));
    const double a = out.a[k == N ? N - 1 : k];
    for (Eigen::Index i = 0; i < m; ++i) {
      const double rs = std::abs(hq[i]) * sdot / limits.max_speed_rad_s[i];
      const double ra = std::abs(hq[i] * a + dhq[i] * out.x[k]) / limits.max_accel_rad_s2[i];
      if (rs > out.limit_ratio[k]) {
        out.limit_ratio[k] = rs;
        out.limiting_wheel[k] = static_cast<std::int8_t>(i);
        out.limiting_kind[k] = LimitKind::kSpeed;
      }
      if (ra > out.limit_ratio[k]) {
        out.limit_ratio[k] = ra;
        out.limiting_wheel[k] = static_cast<std::int8_t>(i);
        out.limiting_kind[k] = LimitKind::kAccel;
      }
    }
  }
  return out;
}

}  // namespace mecanumd::motion
