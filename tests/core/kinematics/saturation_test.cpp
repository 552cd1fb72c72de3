// Uniform saturation (core/kinematics/saturation.hpp).

#include "core/kinematics/saturation.hpp"

#include "core/config/config_json.hpp"
#include "tests/core/kinematics/test_support.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>

namespace mecanumd {
namespace {

using test_support::AllPresetPaths;
using test_support::PresetPath;

constexpr std::uint64_t kSeed = 1977;

ChassisKinematics PaperKinematics() { return ChassisKinematics(LoadConfigFile(PresetPath("paper_mecanum.json")).wheels); }

WheelVector Vec(std::initializer_list<double> values) {
  WheelVector v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

TEST(Saturation, WithinLimitsKeepsScaleOneAndNoLimitingWheel) {
  const ChassisKinematics kin = PaperKinematics();
  const BodyTwist twist{.wz_rad_s = 0.5, .vx_m_s = 0.3, .vy_m_s = -0.2};
  const SaturatedTwist sat = SaturateTwist(kin, twist);
  EXPECT_EQ(sat.wheels.scale, 1.0);
  EXPECT_FALSE(sat.wheels.limiting_wheel.has_value());
  EXPECT_EQ(sat.twist, twist);
  EXPECT_EQ(sat.wheels.wheel_speed_rad_s, kin.Inverse(twist));
}

TEST(Saturation, ExactlyAtTheLimitIsWithinLimits) {
  const SaturatedWheelSpeeds sat = DesaturateWheelSpeeds(Vec({30.0, -30.0, 10.0, 0.0}), Vec({30.0, 30.0, 30.0, 30.0}));
  EXPECT_EQ(sat.scale, 1.0);
  EXPECT_FALSE(sat.limiting_wheel.has_value());
}

TEST(Saturation, ZeroTwistIsWithinLimits) {
  const SaturatedTwist sat = SaturateTwist(PaperKinematics(), {});
  EXPECT_EQ(sat.wheels.scale, 1.0);
  EXPECT_FALSE(sat.wheels.limiting_wheel.has_value());
  EXPECT_EQ(sat.wheels.wheel_speed_rad_s.norm(), 0.0);
}

TEST(Saturation, KeepsDirectionWhenOneWheelBinds) {
  const ChassisKinematics kin = PaperKinematics();
  // (wz, vx, vy) = (1, 1, 0.5): u = 20 (-0.45 + 1 - 0.5, 0.45 + 1 + 0.5, ...) -> front_right = 39 rad/s.
  const BodyTwist twist{.wz_rad_s = 1.0, .vx_m_s = 1.0, .vy_m_s = 0.5};
  const SaturatedTwist sat = SaturateTwist(kin, twist);
  ASSERT_TRUE(sat.wheels.limiting_wheel.has_value());
  EXPECT_EQ(kin.wheel_name(*sat.wheels.limiting_wheel), "front_right");
  EXPECT_NEAR(sat.wheels.scale, 30.0 / 39.0, 1e-15);
  // Parallel to the request: the same factor on every component.
  EXPECT_DOUBLE_EQ(sat.twist.wz_rad_s, twist.wz_rad_s * sat.wheels.scale);
  EXPECT_DOUBLE_EQ(sat.twist.vx_m_s, twist.vx_m_s * sat.wheels.scale);
  EXPECT_DOUBLE_EQ(sat.twist.vy_m_s, twist.vy_m_s * sat.wheels.scale);
  EXPECT_EQ(sat.wheels.wheel_speed_rad_s[1], 30.0);  // exactly on the limit
}

TEST(Saturation, RandomOverLimitTwistsKeepDirectionAndPutTheBindingWheelExactlyAtItsLimit) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path + ", seed " + std::to_string(kSeed));
    const ChassisKinematics kin(LoadConfigFile(path).wheels);
    const WheelVector& limit = kin.max_wheel_speed_rad_s();
    std::mt19937_64 rng(kSeed);
    std::uniform_real_distribution<double> wz(-40.0, 40.0);
    std::uniform_real_distribution<double> v(-10.0, 10.0);
    int saturated = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      SCOPED_TRACE("trial " + std::to_string(trial));
      const BodyTwist twist{wz(rng), v(rng), v(rng)};
      const WheelVector raw = kin.Inverse(twist);
      const SaturatedTwist sat = SaturateTwist(kin, twist);
      const double k = sat.wheels.scale;
      ASSERT_GT(k, 0.0);
      ASSERT_LE(k, 1.0);
      // The twist keeps its direction: it is k times the request.
      ASSERT_EQ(sat.twist, twist.Scaled(k));
      // Every wheel within its limit, and the wheels match the scaled twist.
      for (Eigen::Index i = 0; i < raw.size(); ++i) ASSERT_LE(std::abs(sat.wheels.wheel_speed_rad_s[i]), limit[i]);
      ASSERT_LT((sat.wheels.wheel_speed_rad_s - kin.Inverse(sat.twist)).norm(), 1e-9 * limit.maxCoeff());
      const double worst = (raw.cwiseAbs().array() / limit.array()).maxCoeff();
      if (worst <= 1.0) {
        ASSERT_EQ(k, 1.0);
        ASSERT_FALSE(sat.wheels.limiting_wheel.has_value());
        continue;
      }
      ++saturated;
      ASSERT_TRUE(sat.wheels.limiting_wheel.has_value());
      const auto b = static_cast<Eigen::Index>(sat.wheels.limiting_wheel->value);
      // The binding wheel is the one furthest over its limit, and it lands exactly on it, sign kept.
      ASSERT_DOUBLE_EQ(std::abs(raw[b]) / limit[b], worst);
      ASSERT_EQ(sat.wheels.wheel_speed_rad_s[b], std::copysign(limit[b], raw[b]));
      ASSERT_NEAR(k, 1.0 / worst, 1e-15);
    }
    EXPECT_GT(saturated, 100);  // the test did exercise saturation
  }
}

TEST(Saturation, NeverClipsASingleWheel) {
  // A clipped wheel would change the ratios between wheels (and bend the path).
  const WheelVector raw = Vec({50.0, -10.0, 25.0, -60.0});
  const SaturatedWheelSpeeds sat = DesaturateWheelSpeeds(raw, Vec({30.0, 30.0, 30.0, 30.0}));
  EXPECT_DOUBLE_EQ(sat.scale, 0.5);
  ASSERT_TRUE(sat.limiting_wheel.has_value());
  EXPECT_EQ(sat.limiting_wheel->value, 3);
  for (Eigen::Index i = 0; i < raw.size(); ++i) {
    EXPECT_DOUBLE_EQ(sat.wheel_speed_rad_s[i], 0.5 * raw[i]) << "wheel " << i;
  }
  // front_left (50) is over the limit too, but it is scaled, not clipped to 30.
  EXPECT_DOUBLE_EQ(sat.wheel_speed_rad_s[0], 25.0);
  EXPECT_EQ(sat.wheel_speed_rad_s[3], -30.0);
}

TEST(Saturation, UsesEachWheelsOwnLimit) {
  // Same speeds, different limits: the wheel with the smallest limit/|u| binds.
  const SaturatedWheelSpeeds sat = DesaturateWheelSpeeds(Vec({20.0, 20.0, 20.0}), Vec({40.0, 10.0, 25.0}));
  ASSERT_TRUE(sat.limiting_wheel.has_value());
  EXPECT_EQ(sat.limiting_wheel->value, 1);
  EXPECT_DOUBLE_EQ(sat.scale, 0.5);
  EXPECT_EQ(sat.wheel_speed_rad_s[1], 10.0);
}

TEST(Saturation, NegativeBindingWheelKeepsItsSign) {
  const SaturatedWheelSpeeds sat = DesaturateWheelSpeeds(Vec({-90.0, 30.0, 0.0}), Vec({30.0, 30.0, 30.0}));
  EXPECT_EQ(sat.wheel_speed_rad_s[0], -30.0);
  EXPECT_DOUBLE_EQ(sat.wheel_speed_rad_s[1], 10.0);
  EXPECT_EQ(sat.wheel_speed_rad_s[2], 0.0);
}

TEST(Saturation, NonFiniteInputIsRefusedNeverPassedThrough) {
  WheelVector limits(3);
  limits << 10, 10, 10;
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    WheelVector u(3);
    u << 1.0, bad, 2.0;
    const SaturatedWheelSpeeds sat = DesaturateWheelSpeeds(u, limits);
    EXPECT_FALSE(sat.valid);
    EXPECT_EQ(sat.scale, 0.0);
    ASSERT_TRUE(sat.limiting_wheel);
    EXPECT_EQ(sat.limiting_wheel->value, 1);
    EXPECT_TRUE((sat.wheel_speed_rad_s.array() == 0.0).all());
  }
  WheelVector u(3);
  u << 1, 2, 3;
  WheelVector nan_limit = limits;
  nan_limit[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(DesaturateWheelSpeeds(u, nan_limit).valid);
  EXPECT_TRUE(DesaturateWheelSpeeds(u, limits).valid);
}

}  // namespace
}  // namespace mecanumd
