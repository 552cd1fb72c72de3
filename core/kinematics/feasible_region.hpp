#pragma once
// The paper's second question: the largest chassis velocity the wheel-speed
// limits allow. The feasible set {V : |H(0) V|_i <= limit_i} is a convex
// polytope in (wz, vx, vy); these functions answer exactly (no sampling).

#include "core/kinematics/kinematics.hpp"

#include <vector>

namespace mecanumd {

struct MaxTwistResult {
  double scale{0.0};                       ///< largest k with |H(0) (k d)|_i <= limit_i for all i
  BodyTwist twist;                         ///< k * d
  std::vector<WheelIndex> limiting_wheels; ///< wheels at their limit at k * d
};

/// Largest multiple of a non-zero direction d that respects every wheel limit.
/// Throws std::invalid_argument for a zero or non-finite direction. Not RT (allocates the list).
[[nodiscard]] MaxTwistResult MaxTwistAlong(const ChassisKinematics& kinematics, const BodyTwist& direction_B);

struct PlanarVelocity {
  double vx_m_s{0.0};
  double vy_m_s{0.0};
  bool operator==(const PlanarVelocity&) const = default;
};

/// Cross-section of the feasible polytope at a fixed yaw rate: a convex polygon
/// in (vx, vy), vertices counter-clockwise, each on (at least) two wheel limits.
/// Empty when the yaw rate alone exceeds a wheel's limit. Not RT.
[[nodiscard]] std::vector<PlanarVelocity> FeasibleRegion(const ChassisKinematics& kinematics, double wz_rad_s);

}  // namespace mecanumd
