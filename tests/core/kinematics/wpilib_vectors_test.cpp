// Independent test vectors: the numbers (not the code) of WPILib's own Mecanum
// test suite, converted to this project's conventions, run through our
// ChassisKinematics, DesaturateWheelSpeeds and Odometry.
//
// Source: wpilibsuite/allwpilib,
//   wpimath/src/test/native/cpp/kinematics/MecanumDriveKinematicsTest.cpp
//     (commit 901fc555f4be97a8b9aed7cac7cab779f941beb1; test names below),
//   the same file's later revision (namespace wpi::math, MecanumDriveWheelVelocities)
//     for DesaturateNegativeVelocities,
//   wpimath/src/test/native/cpp/kinematics/MecanumDriveOdometryTest.cpp
//     (commit b5da6f1ec28f4936ca6b06d40577581fa09eff0d) for 90DegreeTurn and TwoIterations.
//
// Conversion, the same for every vector:
//  * Geometry. WPILib's fixture puts the wheels at fl (12, 12), fr (12, -12),
//    bl (-12, 12), br (-12, -12) m: the paper's table 1 with l = w = 12 m.
//    WPILib has no roller angle; its matrix is the paper's layout with
//    gamma = -45 (front-left), +45 (front-right), -45 (rear-right), +45 (rear-left)
//    and beta = 0. WpilibLayoutIsThePaperLayout checks this from WPILib's own
//    unit-axis vectors instead of assuming it.
//  * Wheel order. WPILib lists (frontLeft, frontRight, rearLeft, rearRight);
//    this project (front_left, front_right, rear_right, rear_left). So WPILib's
//    (a, b, c, d) becomes our (a, b, d, c).
//  * Units. WPILib wheel speeds are m/s at the rim; ours are rad/s about the
//    axle: u = s / r. WPILib has no radius, so any r works; we use kRadius_m.
//    Wheel position deltas (m) over a 1 s step are rim speeds in m/s.
//  * Twist. WPILib's ChassisSpeeds{vx, vy, omega} is our BodyTwist{wz = omega, vx, vy}
//    (same axes: x forward, y left, CCW positive).
//  * Centre of rotation. WPILib's ToWheelSpeeds(speeds, c) rotates about the
//    point c, with (vx, vy) the velocity of c. We have no such argument; the same
//    motion seen at the chassis centre is the twist (omega, vx + omega c_y, vy - omega c_x).
//  * Tolerances. WPILib checks to 0.1. Exact vectors are checked here to 1e-9
//    rad/s; vectors WPILib wrote rounded (e.g. 0.707, 16.971) to 1e-3.

#include "core/kinematics/kinematics.hpp"
#include "core/kinematics/odometry.hpp"
#include "core/kinematics/saturation.hpp"
#include "tests/core/kinematics/test_support.hpp"

#include <gtest/gtest.h>

#include <array>
#include <numbers>

namespace mecanumd {
namespace {

constexpr double kL_m = 12.0;
constexpr double kW_m = 12.0;
constexpr double kRadius_m = 0.05;
constexpr double kLimit_rad_s = 1e6;  // high enough never to bind, except in the desaturation tests
constexpr double kExact = 1e-9;
constexpr double kRounded = 1e-3;

// WPILib's (frontLeft, frontRight, rearLeft, rearRight) rim speeds in m/s.
struct WpilibWheels {
  double front_left_m_s, front_right_m_s, rear_left_m_s, rear_right_m_s;
};

// -> our order (front_left, front_right, rear_right, rear_left), rad/s.
WheelVector ToOurs(const WpilibWheels& s) {
  WheelVector u(4);
  u << s.front_left_m_s, s.front_right_m_s, s.rear_right_m_s, s.rear_left_m_s;
  return u / kRadius_m;
}

ChassisKinematics WpilibFixture(double limit_rad_s = kLimit_rad_s) {
  return ChassisKinematics(test_support::PaperLayout(kL_m, kW_m, kRadius_m, limit_rad_s));
}

void ExpectWheels(const WheelVector& actual, const WpilibWheels& expected, double tol_m_s) {
  const WheelVector e = ToOurs(expected);
  ASSERT_EQ(actual.size(), 4);
  const char* names[] = {"front_left", "front_right", "rear_right", "rear_left"};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(actual[i], e[i], tol_m_s / kRadius_m) << names[i];
}

void ExpectTwist(const BodyTwist& actual, double vx, double vy, double omega, double tol) {
  EXPECT_NEAR(actual.vx_m_s, vx, tol);
  EXPECT_NEAR(actual.vy_m_s, vy, tol);
  EXPECT_NEAR(actual.wz_rad_s, omega, tol);
}

// ChassisSpeeds about a centre of rotation c -> our body twist at the chassis centre.
BodyTwist AboutCentre(double vx, double vy, double omega, double cx, double cy) {
  return {.wz_rad_s = omega, .vx_m_s = vx + omega * cy, .vy_m_s = vy - omega * cx};
}

// WPILib's StraightLine/Strafe/Rotation inverse tests give the columns of its
// matrix; they must be our H(0) (times r) for l = w = 12, gamma = -45/+45/-45/+45.
TEST(WpilibVectors, WpilibLayoutIsThePaperLayout) {
  const ChassisKinematics kin = WpilibFixture();
  const HMatrix Hr = kin.H() * kRadius_m;
  // StraightLineInverseKinematics: vx = 5 -> (5, 5, 5, 5), i.e. column vx = 1.
  // StrafeInverseKinematics: vy = 4 -> (-4, 4, 4, -4), i.e. column vy = (-1, 1, 1, -1) in WPILib order.
  // RotationInverseKinematics: omega = 2 pi -> (-150.796.., 150.796.., -150.796.., 150.796..) = 2 pi (-24, 24, -24, 24).
  const WheelVector vx_col = ToOurs({1, 1, 1, 1}) * kRadius_m;
  const WheelVector vy_col = ToOurs({-1, 1, 1, -1}) * kRadius_m;
  const WheelVector wz_col = ToOurs({-24, 24, -24, 24}) * kRadius_m;
  EXPECT_LT((Hr.col(1) - vx_col).norm(), 1e-12);
  EXPECT_LT((Hr.col(2) - vy_col).norm(), 1e-12);
  EXPECT_LT((Hr.col(0) - wz_col).norm(), 1e-12);
}

// MecanumDriveKinematicsTest.StraightLineInverseKinematics
TEST(WpilibVectors, StraightLineInverseKinematics) {
  ExpectWheels(WpilibFixture().Inverse({.wz_rad_s = 0, .vx_m_s = 5, .vy_m_s = 0}), {5, 5, 5, 5}, kExact);
}

// MecanumDriveKinematicsTest.StrafeInverseKinematics
TEST(WpilibVectors, StrafeInverseKinematics) {
  ExpectWheels(WpilibFixture().Inverse({.wz_rad_s = 0, .vx_m_s = 0, .vy_m_s = 4}), {-4, 4, 4, -4}, kExact);
}

// MecanumDriveKinematicsTest.RotationInverseKinematics (150.79644737 = 48 pi, given to 8 decimals)
TEST(WpilibVectors, RotationInverseKinematics) {
  ExpectWheels(WpilibFixture().Inverse({.wz_rad_s = 2 * std::numbers::pi, .vx_m_s = 0, .vy_m_s = 0}),
               {-150.79644737, 150.79644737, -150.79644737, 150.79644737}, 1e-8);
}

// MecanumDriveKinematicsTest.MixedRotationTranslationInverseKinematics
TEST(WpilibVectors, MixedRotationTranslationInverseKinematics) {
  ExpectWheels(WpilibFixture().Inverse({.wz_rad_s = 1, .vx_m_s = 2, .vy_m_s = 3}), {-25, 29, -19, 23}, kExact);
}

// MecanumDriveKinematicsTest.OffCenterRotationInverseKinematics: omega = 1 about m_fl = (12, 12).
TEST(WpilibVectors, OffCenterRotationInverseKinematics) {
  ExpectWheels(WpilibFixture().Inverse(AboutCentre(0, 0, 1, 12, 12)), {0, 24, -24, 48}, kExact);
}

// MecanumDriveKinematicsTest.OffCenterTranslationRotationInverseKinematics: (5, 2, 1) about m_fl.
TEST(WpilibVectors, OffCenterTranslationRotationInverseKinematics) {
  ExpectWheels(WpilibFixture().Inverse(AboutCentre(5, 2, 1, 12, 12)), {3, 31, -17, 51}, kExact);
}

// MecanumDriveKinematicsTest.StraightLineForwardKinematics
TEST(WpilibVectors, StraightLineForwardKinematics) {
  const ForwardResult fk = WpilibFixture().Forward(ToOurs({5, 5, 5, 5}));
  ExpectTwist(fk.twist, 5, 0, 0, kExact);
  EXPECT_LT(fk.residual.norm(), 1e-9);
}

// MecanumDriveKinematicsTest.StrafeForwardKinematics
TEST(WpilibVectors, StrafeForwardKinematics) {
  ExpectTwist(WpilibFixture().Forward(ToOurs({-5, 5, 5, -5})).twist, 0, 5, 0, kExact);
}

// MecanumDriveKinematicsTest.RotationForwardKinematics
TEST(WpilibVectors, RotationForwardKinematics) {
  const BodyTwist t =
      WpilibFixture().Forward(ToOurs({-150.79644737, 150.79644737, -150.79644737, 150.79644737})).twist;
  ExpectTwist(t, 0, 0, 2 * std::numbers::pi, 1e-9);
}

// MecanumDriveKinematicsTest.MixedRotationTranslationForwardKinematics (a rounded, slightly
// inconsistent set: both libraries answer with the least-squares twist).
TEST(WpilibVectors, MixedRotationTranslationForwardKinematics) {
  ExpectTwist(WpilibFixture().Forward(ToOurs({-17.677670, 20.506097, -13.435, 16.26})).twist, 1.41335, 2.1221, 0.707,
              kRounded);
}

// MecanumDriveKinematicsTest.OffCenterRotationForwardKinematics (forward kinematics has no centre of rotation)
TEST(WpilibVectors, OffCenterRotationForwardKinematics) {
  ExpectTwist(WpilibFixture().Forward(ToOurs({0, 16.971, -16.971, 33.941})).twist, 8.48525, -8.48525, 0.707, kRounded);
}

// MecanumDriveKinematicsTest.OffCenterTranslationRotationForwardKinematics
TEST(WpilibVectors, OffCenterTranslationRotationForwardKinematics) {
  ExpectTwist(WpilibFixture().Forward(ToOurs({2.12, 21.92, -12.02, 36.06})).twist, 12.02, -7.07, 0.707, kRounded);
}

// MecanumDriveKinematicsTest.Desaturate: (5, 6, 4, 7) m/s with a 5.5 m/s limit -> each times 5.5 / 7.
// The limit becomes 5.5 / r rad/s on every wheel.
TEST(WpilibVectors, Desaturate) {
  const ChassisKinematics kin = WpilibFixture(5.5 / kRadius_m);
  const SaturatedWheelSpeeds sat = DesaturateWheelSpeeds(ToOurs({5, 6, 4, 7}), kin.max_wheel_speed_rad_s());
  const double k = 5.5 / 7.0;
  ExpectWheels(sat.wheel_speed_rad_s, {5 * k, 6 * k, 4 * k, 7 * k}, 1e-9);
  EXPECT_NEAR(sat.scale, k, 1e-15);
  ASSERT_TRUE(sat.limiting_wheel.has_value());
  EXPECT_EQ(kin.wheel_name(*sat.limiting_wheel), "rear_right");  // WPILib's 4th, our 3rd
}

// MecanumDriveKinematicsTest.DesaturateNegativeVelocities (later revision): (-5, 6, 4, -7), 5.5 m/s.
TEST(WpilibVectors, DesaturateNegativeVelocities) {
  const ChassisKinematics kin = WpilibFixture(5.5 / kRadius_m);
  const SaturatedWheelSpeeds sat = DesaturateWheelSpeeds(ToOurs({-5, 6, 4, -7}), kin.max_wheel_speed_rad_s());
  const double k = 5.5 / 7.0;
  ExpectWheels(sat.wheel_speed_rad_s, {-5 * k, 6 * k, 4 * k, -7 * k}, 1e-9);
  ASSERT_TRUE(sat.limiting_wheel.has_value());
  EXPECT_EQ(kin.wheel_name(*sat.limiting_wheel), "rear_right");
}

// MecanumDriveOdometryTest.90DegreeTurn: from the origin, gyro 0 deg, one update with
// zero deltas, then wheel deltas (-13.328, 39.986, -13.329, 39.986) m with the gyro
// at 90 deg -> pose (8.4855, 8.4855, 90 deg), checked by WPILib to 0.01.
// Conversion: deltas over a 1 s step are rim speeds (m/s); / r, reorder; forward
// kinematics gives the body twist; Odometry::Update(twist, 1 s, gyro heading).
TEST(WpilibVectors, OdometryNinetyDegreeTurn) {
  const ChassisKinematics kin = WpilibFixture();
  Odometry odo;
  odo.Update({}, 1.0, 0.0);
  const BodyTwist twist = kin.Forward(ToOurs({-13.328, 39.986, -13.329, 39.986})).twist;
  const Pose2d& p = odo.Update(twist, 1.0, std::numbers::pi / 2);
  EXPECT_NEAR(p.x_m, 8.4855, kRounded);
  EXPECT_NEAR(p.y_m, 8.4855, kRounded);
  EXPECT_NEAR(p.theta_rad, std::numbers::pi / 2, 1e-12);
}

// MecanumDriveOdometryTest.TwoIterations: zero deltas, then 0.3536 m on every wheel,
// gyro 0 -> (0.3536, 0, 0).
TEST(WpilibVectors, OdometryTwoIterations) {
  const ChassisKinematics kin = WpilibFixture();
  Odometry odo;
  odo.Update(kin.Forward(ToOurs({0, 0, 0, 0})).twist, 1.0, 0.0);
  const Pose2d& p = odo.Update(kin.Forward(ToOurs({0.3536, 0.3536, 0.3536, 0.3536})).twist, 1.0, 0.0);
  EXPECT_NEAR(p.x_m, 0.3536, 1e-12);
  EXPECT_NEAR(p.y_m, 0.0, 1e-12);
  EXPECT_NEAR(p.theta_rad, 0.0, 1e-12);
}

}  // namespace
}  // namespace mecanumd
