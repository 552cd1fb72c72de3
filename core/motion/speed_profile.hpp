#pragma once
// Time-optimal speed along a path under every wheel's speed and acceleration
// limits: TOPP-RA (Pham & Pham 2018, "A new approach to time-optimal path
// parameterization based on reachability analysis"). Pure maths.
//
// With world q(s) = (phi, x, y) and u = H(phi(s)) q'(s) s_dot the wheel speeds,
//   du/dt = H q' s_ddot + d/ds(H q') s_dot^2,
// so with x = s_dot^2 and a = s_ddot every wheel limit is linear in (a, x):
//   x <= (umax_i / |(H q')_i|)^2,   |(H q')_i a + (d/ds(H q'))_i x| <= amax_i.
// On a grid s_0..s_N (x_{k+1} = x_k + 2 (s_{k+1} - s_k) a_k) a backward pass
// computes the controllable set [lo_k, hi_k] of each stage (two 2-variable LPs,
// solved exactly by enumerating the vertices), and a forward pass takes the
// largest a_k that keeps x_{k+1} controllable. Starts and ends at rest.

#include "core/kinematics/kinematics.hpp"
#include "core/motion/path.hpp"

#include <cstdint>
#include <vector>

namespace mecanumd::motion {

/// Per-wheel magnitudes the profile must respect, in config order.
struct WheelLimitSet {
  WheelVector max_speed_rad_s;
  WheelVector max_accel_rad_s2;
};

/// Which limit is tight at a grid point.
enum class LimitKind : std::uint8_t { kNone, kSpeed, kAccel, kStop };

struct SpeedProfile {
  std::vector<double> s;        ///< grid, s_0 = 0 .. s_N = path length
  std::vector<double> x;        ///< s_dot^2 at each grid point (x_0 = x_N = 0)
  std::vector<double> a;        ///< s_ddot on [s_k, s_k+1] (last entry 0)
  std::vector<double> t_s;      ///< time at each grid point
  std::vector<std::int8_t> limiting_wheel;  ///< wheel at its limit (-1 none)
  std::vector<LimitKind> limiting_kind;
  std::vector<double> limit_ratio;          ///< max over wheels of |u|/umax and |du/dt|/amax
  [[nodiscard]] double duration_s() const { return t_s.empty() ? 0.0 : t_s.back(); }
};

/// Grid points beyond this are not used (the step grows instead).
inline constexpr std::size_t kMaxGridPoints = 40000;

/// The wheel-speed row (H q')(s) and its derivative d/ds (H q')(s) at one path point.
void WheelRows(const ChassisKinematics& kinematics, const PathPoint& p, WheelVector& h_dq, WheelVector& d_h_dq);

/// Computes the time-optimal profile. `grid_step` 0 picks one from the length.
/// Throws MotionError (code "infeasible") if no profile exists.
[[nodiscard]] SpeedProfile PlanSpeedProfile(const ChassisKinematics& kinematics, const Path& path,
                                            const WheelLimitSet& limits, double grid_step = 0.0);

}  // namespace mecanumd::motion
