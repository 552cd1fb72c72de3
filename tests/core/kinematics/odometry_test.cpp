// Exact SE(2) dead reckoning (core/kinematics/odometry.hpp), Modern Robotics 13.4.

#include "core/kinematics/odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace mecanumd {
namespace {

constexpr double kPi = std::numbers::pi;

// Pose after holding a constant body twist for t seconds from pose p0, written
// as a point on a circle: the centre c = p0 + R(theta0) (-vy, vx) / wz, and the
// chassis sits at c + R(theta0 + wz t) (vy, -vx) / wz.
Pose2d AnalyticArc(const Pose2d& p0, const BodyTwist& v, double t_s) {
  const double c0 = std::cos(p0.theta_rad);
  const double s0 = std::sin(p0.theta_rad);
  const double cx = p0.x_m + (c0 * -v.vy_m_s - s0 * v.vx_m_s) / v.wz_rad_s;
  const double cy = p0.y_m + (s0 * -v.vy_m_s + c0 * v.vx_m_s) / v.wz_rad_s;
  const double th = p0.theta_rad + v.wz_rad_s * t_s;
  const double c = std::cos(th);
  const double s = std::sin(th);
  return {cx + (c * v.vy_m_s + s * v.vx_m_s) / v.wz_rad_s, cy + (s * v.vy_m_s - c * v.vx_m_s) / v.wz_rad_s,
          WrapAngle(th)};
}

void ExpectPoseNear(const Pose2d& actual, const Pose2d& expected, double tol) {
  EXPECT_NEAR(actual.x_m, expected.x_m, tol);
  EXPECT_NEAR(actual.y_m, expected.y_m, tol);
  EXPECT_NEAR(WrapAngle(actual.theta_rad - expected.theta_rad), 0.0, tol);
}

TEST(IntegrateTwist, ConstantTwistArcLandsExactlyOnTheAnalyticCircle) {
  const Pose2d start{.x_m = 1.0, .y_m = -2.0, .theta_rad = 0.3};
  const BodyTwist twist{.wz_rad_s = 0.8, .vx_m_s = 0.6, .vy_m_s = -0.25};
  // One step of 3 s and 3000 steps of 1 ms both land on the circle: the
  // exponential is exact for a constant twist, so step size does not matter.
  ExpectPoseNear(IntegrateTwist(start, twist, 3.0), AnalyticArc(start, twist, 3.0), 1e-12);
  Pose2d p = start;
  for (int step = 1; step <= 3000; ++step) {
    p = IntegrateTwist(p, twist, 1e-3);
    if (step % 500 == 0) {
      SCOPED_TRACE("step " + std::to_string(step));
      ExpectPoseNear(p, AnalyticArc(start, twist, step * 1e-3), 1e-11);
    }
  }
}

TEST(IntegrateTwist, ForwardAtHalfAMetrePerSecondForTwoSecondsGoesOneMetre) {
  Pose2d p{};
  for (int step = 0; step < 2000; ++step) p = IntegrateTwist(p, {.wz_rad_s = 0.0, .vx_m_s = 0.5, .vy_m_s = 0.0}, 1e-3);
  ExpectPoseNear(p, {1.0, 0.0, 0.0}, 1e-12);
}

TEST(IntegrateTwist, ForwardIsAlongTheHeading) {
  const Pose2d p = IntegrateTwist({0.0, 0.0, kPi / 2}, {.wz_rad_s = 0.0, .vx_m_s = 1.0, .vy_m_s = 0.0}, 1.0);
  ExpectPoseNear(p, {0.0, 1.0, kPi / 2}, 1e-15);
  // Strafing left at heading pi/2 moves along world -x.
  const Pose2d q = IntegrateTwist({0.0, 0.0, kPi / 2}, {.wz_rad_s = 0.0, .vx_m_s = 0.0, .vy_m_s = 1.0}, 1.0);
  ExpectPoseNear(q, {-1.0, 0.0, kPi / 2}, 1e-15);
}

TEST(IntegrateTwist, QuarterCircleOfRadiusOneEndsAtOneOneFacingY) {
  // vx = R wz with R = 1 m, wz = pi/2 rad/s for 1 s.
  const BodyTwist twist{.wz_rad_s = kPi / 2, .vx_m_s = kPi / 2, .vy_m_s = 0.0};
  ExpectPoseNear(IntegrateTwist({}, twist, 1.0), {1.0, 1.0, kPi / 2}, 1e-15);
  Pose2d p{};
  for (int step = 0; step < 1000; ++step) p = IntegrateTwist(p, twist, 1e-3);
  ExpectPoseNear(p, {1.0, 1.0, kPi / 2}, 1e-12);
}

TEST(IntegrateTwist, PureRotationStaysInPlaceAndWrapsTheHeading) {
  const Pose2d p = IntegrateTwist({2.0, 3.0, 3.0}, {.wz_rad_s = 1.0, .vx_m_s = 0.0, .vy_m_s = 0.0}, 0.5);
  EXPECT_EQ(p.x_m, 2.0);
  EXPECT_EQ(p.y_m, 3.0);
  EXPECT_NEAR(p.theta_rad, 3.5 - 2 * kPi, 1e-15);
}

TEST(IntegrateTwist, TinyYawRateUsesTheSeriesContinuously) {
  // Either side of the 1e-9 rad switch between the series and the closed form.
  const BodyTwist below{.wz_rad_s = 0.9e-9, .vx_m_s = 1.0, .vy_m_s = 0.5};
  const BodyTwist above{.wz_rad_s = 1.1e-9, .vx_m_s = 1.0, .vy_m_s = 0.5};
  const Pose2d a = IntegrateTwist({}, below, 1.0);
  const Pose2d b = IntegrateTwist({}, above, 1.0);
  EXPECT_NEAR(a.x_m, b.x_m, 1e-9);
  EXPECT_NEAR(a.y_m, b.y_m, 1e-9);
  EXPECT_NEAR(a.x_m, 1.0, 1e-9);
  EXPECT_NEAR(a.y_m, 0.5, 1e-9);
}

TEST(WrapAngle, MapsIntoHalfOpenIntervalMinusPiToPi) {
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-5 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_EQ(WrapAngle(0.25), 0.25);
}

TEST(Odometry, IntegratesUpdatesFromTheInitialPose) {
  Odometry odo({.x_m = 1.0, .y_m = 1.0, .theta_rad = 0.0});
  for (int i = 0; i < 100; ++i) odo.Update({.wz_rad_s = 0.0, .vx_m_s = 1.0, .vy_m_s = 0.0}, 0.01);
  ExpectPoseNear(odo.pose(), {2.0, 1.0, 0.0}, 1e-12);
  odo.Reset({});
  EXPECT_EQ(odo.pose(), Pose2d{});
}

TEST(Odometry, NinetyDegreeTurnFromWheelTwistsEndsFacingY) {
  Odometry odo;
  const BodyTwist twist{.wz_rad_s = kPi / 2, .vx_m_s = kPi / 2, .vy_m_s = 0.0};
  for (int i = 0; i < 1000; ++i) odo.Update(twist, 1e-3);
  ExpectPoseNear(odo.pose(), {1.0, 1.0, kPi / 2}, 1e-12);
}

TEST(Odometry, GyroHeadingReplacesTheIntegratedOne) {
  Odometry odo;
  // The wheels claim a 2 rad/s spin (they slip); the gyro says the heading stays 0.
  odo.Update({.wz_rad_s = 2.0, .vx_m_s = 1.0, .vy_m_s = 0.0}, 1.0, 0.0);
  ExpectPoseNear(odo.pose(), {1.0, 0.0, 0.0}, 1e-15);
  // Now the wheels claim no rotation, the gyro reports a quarter turn: the arc
  // follows the gyro (radius 1 / (pi/2) = 2/pi).
  const Pose2d& p = odo.Update({.wz_rad_s = 0.0, .vx_m_s = 1.0, .vy_m_s = 0.0}, 1.0, kPi / 2);
  ExpectPoseNear(p, {1.0 + 2.0 / kPi, 2.0 / kPi, kPi / 2}, 1e-15);
  EXPECT_EQ(p.theta_rad, kPi / 2);
}

TEST(Odometry, GyroTurnOnTheFirstUpdateIsMeasuredFromTheInitialHeading) {
  // As WPILib's Odometry does after ResetPosition: the heading before the first
  // update is the pose's own, so a gyro quarter turn in the first step is an arc.
  Odometry odo({.x_m = 0.0, .y_m = 0.0, .theta_rad = 0.0});
  const Pose2d& p = odo.Update({.wz_rad_s = 0.0, .vx_m_s = kPi / 2, .vy_m_s = 0.0}, 1.0, kPi / 2);
  ExpectPoseNear(p, {1.0, 1.0, kPi / 2}, 1e-15);
}

TEST(Odometry, GyroHeadingWrapsAcrossPi) {
  Odometry odo({.x_m = 0.0, .y_m = 0.0, .theta_rad = kPi - 0.05});
  // -pi + 0.05 is 0.1 rad further CCW, not 2 pi - 0.1 back.
  const Pose2d& p = odo.Update({.wz_rad_s = 0.0, .vx_m_s = 0.0, .vy_m_s = 0.0}, 0.01, -kPi + 0.05);
  EXPECT_NEAR(p.theta_rad, -kPi + 0.05, 1e-15);
  EXPECT_NEAR(p.x_m, 0.0, 1e-15);
}

TEST(Odometry, MixingGyroAndWheelOnlyUpdatesKeepsOneHeading) {
  Odometry odo;
  odo.Update({.wz_rad_s = 0.0, .vx_m_s = 0.0, .vy_m_s = 0.0}, 0.01, 0.0);
  // Gyro drops out for a step: the wheels turn the chassis a quarter turn in place.
  odo.Update({.wz_rad_s = kPi / 2, .vx_m_s = 0.0, .vy_m_s = 0.0}, 1.0);
  EXPECT_NEAR(odo.pose().theta_rad, kPi / 2, 1e-15);
  // Gyro back and agreeing (pi/2, no further turn): driving forward goes along +y.
  const Pose2d& p = odo.Update({.wz_rad_s = 0.0, .vx_m_s = 1.0, .vy_m_s = 0.0}, 1.0, kPi / 2);
  ExpectPoseNear(p, {0.0, 1.0, kPi / 2}, 1e-15);
}

}  // namespace
}  // namespace mecanumd
