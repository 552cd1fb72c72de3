// The paper's second question (core/kinematics/feasible_region.hpp): the
// largest twist along a direction, and the feasible (vx, vy) polygon at a yaw rate.

#include "core/kinematics/feasible_region.hpp"

#include "core/config/config_json.hpp"
#include "core/kinematics/saturation.hpp"
#include "tests/core/kinematics/test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace mecanumd {
namespace {

using test_support::AllPresetPaths;
using test_support::PresetPath;

constexpr std::uint64_t kSeed = 4242;

ChassisKinematics Load(const std::string& path) { return ChassisKinematics(LoadConfigFile(path).wheels); }

// Largest |wz| with vx = vy = 0: min_i limit_i / |h_i0|.
double MaxYawRate(const ChassisKinematics& kin) {
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < kin.H().rows(); ++i) {
    if (kin.H()(i, 0) != 0.0) best = std::min(best, kin.max_wheel_speed_rad_s()[i] / std::abs(kin.H()(i, 0)));
  }
  return best;
}

// Wheels whose |u_i| is at its limit (relative tolerance).
std::vector<int> WheelsAtLimit(const ChassisKinematics& kin, const WheelVector& u, double rel_tol) {
  std::vector<int> at;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double limit = kin.max_wheel_speed_rad_s()[i];
    if (std::abs(std::abs(u[i]) - limit) <= rel_tol * limit) at.push_back(static_cast<int>(i));
  }
  return at;
}

bool Feasible(const ChassisKinematics& kin, const WheelVector& u, double rel_tol) {
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    if (std::abs(u[i]) > kin.max_wheel_speed_rad_s()[i] * (1.0 + rel_tol)) return false;
  }
  return true;
}

TEST(MaxTwistAlong, PaperForwardReachesLimitTimesRadiusWithAllFourWheelsBinding) {
  const ChassisKinematics kin = Load(PresetPath("paper_mecanum.json"));
  const MaxTwistResult r = MaxTwistAlong(kin, {.wz_rad_s = 0.0, .vx_m_s = 1.0, .vy_m_s = 0.0});
  EXPECT_NEAR(r.scale, 30.0 * 0.05, 1e-12);  // 1.5 m/s
  EXPECT_NEAR(r.twist.vx_m_s, 1.5, 1e-12);
  EXPECT_EQ(r.limiting_wheels.size(), 4U);
}

TEST(MaxTwistAlong, PaperPureRotationReachesLimitTimesRadiusOverLPlusW) {
  const ChassisKinematics kin = Load(PresetPath("paper_mecanum.json"));
  const MaxTwistResult r = MaxTwistAlong(kin, {.wz_rad_s = -2.0, .vx_m_s = 0.0, .vy_m_s = 0.0});
  EXPECT_NEAR(r.twist.wz_rad_s, -30.0 * 0.05 / 0.45, 1e-12);
  EXPECT_NEAR(r.scale, 30.0 * 0.05 / 0.45 / 2.0, 1e-12);
}

TEST(MaxTwistAlong, IsFeasibleAndTightForRandomDirectionsOnEveryPreset) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path + ", seed " + std::to_string(kSeed));
    const ChassisKinematics kin = Load(path);
    std::mt19937_64 rng(kSeed);
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int trial = 0; trial < 2000; ++trial) {
      SCOPED_TRACE("trial " + std::to_string(trial));
      const BodyTwist d{gauss(rng), gauss(rng), gauss(rng)};
      const MaxTwistResult r = MaxTwistAlong(kin, d);
      ASSERT_TRUE(std::isfinite(r.scale));
      ASSERT_GT(r.scale, 0.0);
      ASSERT_EQ(r.twist, d.Scaled(r.scale));
      const WheelVector u = kin.Inverse(r.twist);
      // Feasible: every wheel within its limit (to rounding).
      ASSERT_TRUE(Feasible(kin, u, 1e-12)) << u.transpose();
      // Tight: the reported wheels are exactly at their limit, and they are all there is.
      ASSERT_FALSE(r.limiting_wheels.empty());
      std::vector<int> reported;
      for (WheelIndex w : r.limiting_wheels) reported.push_back(w.value);
      ASSERT_EQ(reported, WheelsAtLimit(kin, u, 1e-9));
      for (int w : reported) ASSERT_NEAR(std::abs(u[w]), kin.max_wheel_speed_rad_s()[w], 1e-12 * kin.max_wheel_speed_rad_s()[w]);
      // A slightly larger multiple is infeasible.
      ASSERT_FALSE(Feasible(kin, kin.Inverse(d.Scaled(r.scale * (1.0 + 1e-9))), 1e-12));
    }
  }
}

TEST(MaxTwistAlong, AgreesWithSaturatingAnOversizedRequest) {
  const ChassisKinematics kin = Load(PresetPath("youbot.json"));
  const BodyTwist d{.wz_rad_s = 0.3, .vx_m_s = -0.8, .vy_m_s = 0.45};
  const MaxTwistResult r = MaxTwistAlong(kin, d);
  const SaturatedTwist sat = SaturateTwist(kin, d.Scaled(100.0));
  EXPECT_NEAR(sat.wheels.scale * 100.0, r.scale, 1e-12 * r.scale);
  ASSERT_TRUE(sat.wheels.limiting_wheel.has_value());
  EXPECT_NE(std::find(r.limiting_wheels.begin(), r.limiting_wheels.end(), *sat.wheels.limiting_wheel),
            r.limiting_wheels.end());
}

TEST(MaxTwistAlong, ZeroDirectionThrows) {
  const ChassisKinematics kin = Load(PresetPath("paper_mecanum.json"));
  EXPECT_THROW((void)MaxTwistAlong(kin, {}), std::invalid_argument);
}

TEST(MaxTwistAlong, NonFiniteDirectionThrows) {
  const ChassisKinematics kin = Load(PresetPath("paper_mecanum.json"));
  EXPECT_THROW((void)MaxTwistAlong(kin, {.wz_rad_s = 0.0, .vx_m_s = std::nan(""), .vy_m_s = 0.0}), std::invalid_argument);
  EXPECT_THROW((void)MaxTwistAlong(kin, {.wz_rad_s = INFINITY, .vx_m_s = 0.0, .vy_m_s = 0.0}), std::invalid_argument);
}

// Twice the signed area (shoelace): positive for counter-clockwise vertices.
double TwiceSignedArea(const std::vector<PlanarVelocity>& p) {
  double a = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const PlanarVelocity& s = p[i];
    const PlanarVelocity& t = p[(i + 1) % p.size()];
    a += s.vx_m_s * t.vy_m_s - t.vx_m_s * s.vy_m_s;
  }
  return a;
}

void ExpectValidRegion(const ChassisKinematics& kin, double wz, const std::vector<PlanarVelocity>& poly) {
  ASSERT_GE(poly.size(), 3U);
  const double scale = kin.max_wheel_speed_rad_s().maxCoeff();
  EXPECT_GT(TwiceSignedArea(poly), 0.0) << "vertices must be counter-clockwise";
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    SCOPED_TRACE("vertex " + std::to_string(i));
    const PlanarVelocity& a = poly[i];
    const PlanarVelocity& b = poly[(i + 1) % n];
    const PlanarVelocity& c = poly[(i + 2) % n];
    // Convex, strictly turning left at every vertex (no collinear or repeated vertices).
    const double cross = (b.vx_m_s - a.vx_m_s) * (c.vy_m_s - b.vy_m_s) - (b.vy_m_s - a.vy_m_s) * (c.vx_m_s - b.vx_m_s);
    EXPECT_GT(cross, 1e-12);
    const WheelVector u = kin.Inverse({wz, a.vx_m_s, a.vy_m_s});
    EXPECT_TRUE(Feasible(kin, u, 1e-9)) << u.transpose();
    // A vertex is where two boundary lines meet: at least two wheels at their limit.
    EXPECT_GE(WheelsAtLimit(kin, u, 1e-9).size(), 2U) << u.transpose() << " (limit " << scale << ")";
  }
}

TEST(FeasibleRegion, VerticesAreCounterClockwiseConvexFeasibleAndOnWheelLimitsOnEveryPreset) {
  for (const std::string& path : AllPresetPaths()) {
    const ChassisKinematics kin = Load(path);
    const double wz_max = MaxYawRate(kin);
    for (double fraction : {0.0, 0.25, -0.5, 0.9, -0.99}) {
      const double wz = fraction * wz_max;
      SCOPED_TRACE(path + ", wz " + std::to_string(wz));
      ExpectValidRegion(kin, wz, FeasibleRegion(kin, wz));
    }
  }
}

TEST(FeasibleRegion, PaperAtZeroYawRateIsTheSquareWithCornersAtLimitTimesRadius) {
  const ChassisKinematics kin = Load(PresetPath("paper_mecanum.json"));
  const std::vector<PlanarVelocity> poly = FeasibleRegion(kin, 0.0);
  ASSERT_EQ(poly.size(), 4U);
  // |vx - vy| <= L r and |vx + vy| <= L r: corners (+-1.5, 0), (0, +-1.5), L r = 1.5 m/s.
  const std::vector<PlanarVelocity> corners = {{1.5, 0.0}, {0.0, 1.5}, {-1.5, 0.0}, {0.0, -1.5}};
  // Find where the polygon starts, then walk it counter-clockwise.
  std::size_t start = 0;
  while (start < 4 && std::hypot(poly[start].vx_m_s - 1.5, poly[start].vy_m_s) > 1e-12) ++start;
  ASSERT_LT(start, 4U);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(poly[(start + i) % 4].vx_m_s, corners[i].vx_m_s, 1e-12) << i;
    EXPECT_NEAR(poly[(start + i) % 4].vy_m_s, corners[i].vy_m_s, 1e-12) << i;
  }
}

TEST(FeasibleRegion, BoundaryAgreesWithMaxTwistAlong) {
  const ChassisKinematics kin = Load(PresetPath("kiwi_omni.json"));
  const double wz = 0.3 * MaxYawRate(kin);
  for (const PlanarVelocity& v : FeasibleRegion(kin, wz)) {
    // Each vertex is on the boundary, so the largest multiple of it is 1.
    EXPECT_NEAR(MaxTwistAlong(kin, {wz, v.vx_m_s, v.vy_m_s}).scale, 1.0, 1e-9);
  }
}

TEST(FeasibleRegion, EmptyWhenTheYawRateAloneExceedsALimit) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const ChassisKinematics kin = Load(path);
    const double wz_max = MaxYawRate(kin);
    EXPECT_TRUE(FeasibleRegion(kin, 1.01 * wz_max).empty());
    EXPECT_TRUE(FeasibleRegion(kin, -1.01 * wz_max).empty());
    EXPECT_FALSE(FeasibleRegion(kin, 0.99 * wz_max).empty());
  }
}

TEST(FeasibleRegion, NonFiniteYawRateThrows) {
  const ChassisKinematics kin = Load(PresetPath("paper_mecanum.json"));
  EXPECT_THROW((void)FeasibleRegion(kin, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace mecanumd
