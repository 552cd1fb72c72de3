// Frame changes of the value types (core/kinematics/types.hpp).

#include "core/kinematics/types.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <numbers>
#include <random>
#include <string>

namespace mecanumd {
namespace {

constexpr std::uint64_t kSeed = 20240917;

TEST(BodyToWorld, HeadingQuarterTurnMapsForwardToWorldY) {
  const WorldTwist twist_W = BodyToWorld({.wz_rad_s = 0.5, .vx_m_s = 1.0, .vy_m_s = 0.0}, std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(twist_W.wz_rad_s, 0.5);
  EXPECT_NEAR(twist_W.vx_m_s, 0.0, 1e-15);
  EXPECT_NEAR(twist_W.vy_m_s, 1.0, 1e-15);
}

TEST(WorldToBody, HeadingQuarterTurnMapsWorldXToBodyRight) {
  const BodyTwist twist_B = WorldToBody({.wz_rad_s = 0.0, .vx_m_s = 1.0, .vy_m_s = 0.0}, std::numbers::pi / 2);
  EXPECT_NEAR(twist_B.vx_m_s, 0.0, 1e-15);
  EXPECT_NEAR(twist_B.vy_m_s, -1.0, 1e-15);  // world +x is to the body's right (-y)
}

TEST(WorldToBody, InvertsBodyToWorldForRandomTwists) {
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> any(-4.0, 4.0);
  for (int trial = 0; trial < 500; ++trial) {
    SCOPED_TRACE("seed " + std::to_string(kSeed) + ", trial " + std::to_string(trial));
    const BodyTwist twist_B{any(rng), any(rng), any(rng)};
    const double phi_rad = any(rng);
    const BodyTwist back = WorldToBody(BodyToWorld(twist_B, phi_rad), phi_rad);
    EXPECT_NEAR(back.wz_rad_s, twist_B.wz_rad_s, 1e-14);
    EXPECT_NEAR(back.vx_m_s, twist_B.vx_m_s, 1e-14);
    EXPECT_NEAR(back.vy_m_s, twist_B.vy_m_s, 1e-14);
  }
}

TEST(BodyTwist, ScaledAndVectorFormAreThePapersOrder) {
  const BodyTwist t{.wz_rad_s = 1.0, .vx_m_s = 2.0, .vy_m_s = 3.0};
  EXPECT_EQ(t.AsVector(), Eigen::Vector3d(1.0, 2.0, 3.0));  // V_b = (w_z, v_x, v_y)
  EXPECT_EQ(BodyTwist::FromVector(t.AsVector()), t);
  EXPECT_EQ(t.Scaled(0.5), (BodyTwist{0.5, 1.0, 1.5}));
}

}  // namespace
}  // namespace mecanumd
