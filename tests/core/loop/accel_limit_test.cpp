#include "core/loop/accel_limit.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace mecanumd {
namespace {

WheelVector Wheels(std::initializer_list<double> values) {
  WheelVector v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

TEST(AccelLimit, TargetWithinReachIsReturnedExactly) {
  const auto r = LimitWheelAcceleration(Wheels({1, 2, 3}), Wheels({1.05, 1.95, 3.08}), Wheels({0.1, 0.1, 0.1}));
  EXPECT_EQ(r.wheel_speed_rad_s, Wheels({1.05, 1.95, 3.08}));
  EXPECT_EQ(r.scale, 1.0);
  EXPECT_FALSE(r.limiting_wheel.has_value());
}

TEST(AccelLimit, OneCommonFactorKeepsTheDirectionOfTheChange) {
  // Wheel 1 needs the largest fraction of its own step: it sets s = 0.1 / 2.
  const WheelVector previous = Wheels({0, 0, 0, 0});
  const WheelVector target = Wheels({1, -2, 0.5, 1});
  const auto r = LimitWheelAcceleration(previous, target, Wheels({0.1, 0.1, 0.1, 0.2}));
  ASSERT_TRUE(r.limiting_wheel.has_value());
  EXPECT_EQ(r.limiting_wheel->value, 1);
  EXPECT_DOUBLE_EQ(r.scale, 0.05);
  for (Eigen::Index i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(r.wheel_speed_rad_s[i], 0.05 * target[i]);
}

TEST(AccelLimit, EveryWheelStaysWithinItsOwnStep) {
  const WheelVector previous = Wheels({3, -1, 2, 0});
  const WheelVector target = Wheels({-5, 4, 2.5, 7});
  const WheelVector step = Wheels({0.3, 0.05, 0.2, 1.0});
  const auto r = LimitWheelAcceleration(previous, target, step);
  for (Eigen::Index i = 0; i < 4; ++i) {
    EXPECT_LE(std::abs(r.wheel_speed_rad_s[i] - previous[i]), step[i] * (1 + 1e-12)) << i;
  }
  // Straight line: the change is parallel to target - previous.
  const WheelVector change = r.wheel_speed_rad_s - previous;
  const WheelVector wanted = target - previous;
  EXPECT_NEAR((change - r.scale * wanted).norm(), 0.0, 1e-12);
}

TEST(AccelLimit, ZeroStepHoldsThePreviousSpeeds) {
  const auto r = LimitWheelAcceleration(Wheels({1, 2, 3}), Wheels({0, 0, 0}), Wheels({0, 0, 0}));
  EXPECT_EQ(r.wheel_speed_rad_s, Wheels({1, 2, 3}));
  EXPECT_EQ(r.scale, 0.0);
}

TEST(AccelLimit, RepeatedStepsReachTheTargetExactly) {
  WheelVector u = Wheels({0, 0, 0});
  const WheelVector target = Wheels({10, -10, 5});
  int cycles = 0;
  while (u != target && cycles < 1000) {
    u = LimitWheelAcceleration(u, target, Wheels({0.06, 0.06, 0.06})).wheel_speed_rad_s;
    ++cycles;
  }
  EXPECT_EQ(u, target);
  EXPECT_EQ(cycles, 167);  // ceil(10 / 0.06)
}

TEST(AccelLimit, NonFiniteInputIsRefusedNeverPassedThrough) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  WheelVector prev(2), target(2), step(2);
  prev << 1.0, 2.0;
  target << nan, 2.0;
  step << 0.1, 0.1;
  AccelLimitedWheelSpeeds out = LimitWheelAcceleration(prev, target, step);
  EXPECT_FALSE(out.valid);
  ASSERT_TRUE(out.limiting_wheel);
  EXPECT_EQ(out.limiting_wheel->value, 0);
  EXPECT_TRUE((out.wheel_speed_rad_s.array() == 0.0).all());
  target << 1.0, 2.0;
  prev << 1.0, nan;
  EXPECT_FALSE(LimitWheelAcceleration(prev, target, step).valid);
  prev << 1.0, 2.0;
  step << 0.1, nan;
  EXPECT_FALSE(LimitWheelAcceleration(prev, target, step).valid);
  step << 0.1, 0.1;
  EXPECT_TRUE(LimitWheelAcceleration(prev, target, step).valid);
}

}  // namespace
}  // namespace mecanumd
