// ChassisKinematics (core/kinematics/kinematics.hpp): H(0), H(phi), inverse and forward kinematics.

#include "core/kinematics/kinematics.hpp"

#include "core/config/config_json.hpp"
#include "tests/core/kinematics/test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <string>

namespace mecanumd {
namespace {

using test_support::AllPresetPaths;
using test_support::PresetPath;

// Fixed seed for the random round trips; every failure prints it.
constexpr std::uint64_t kSeed = 0x6d6563616e756dULL;  // "mecanum"

// The paper's wheel numbers (1-based) -> config order of config/paper_mecanum.json.
constexpr WheelIndex kWheel1{0};  // front_left
constexpr WheelIndex kWheel2{1};  // front_right
constexpr WheelIndex kWheel3{2};  // rear_right
constexpr WheelIndex kWheel4{3};  // rear_left

double U(const WheelVector& u, WheelIndex i) { return u[i.value]; }

ChassisKinematics PaperKinematics() { return ChassisKinematics(LoadConfigFile(PresetPath("paper_mecanum.json")).wheels); }

TEST(ChassisKinematics, PaperPresetH0EqualsEquation27) {
  const RobotConfig config = LoadConfigFile(PresetPath("paper_mecanum.json"));
  ASSERT_EQ(config.wheels.size(), 4U);
  // l, w and r come from the preset: wheel 1 (front_left) sits at (l, w).
  const double l = config.wheels[0].x_m;
  const double w = config.wheels[0].y_m;
  const double r = config.wheels[0].radius_m;
  // The preset must be the paper's table 1 for eq. 27 to apply at all.
  const double expected_x[] = {l, l, -l, -l};
  const double expected_y[] = {w, -w, -w, w};
  const double expected_gamma_deg[] = {-45, 45, -45, 45};
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE("wheel " + std::to_string(i + 1) + " (" + config.wheels[i].name + ")");
    EXPECT_EQ(config.wheels[i].x_m, expected_x[i]);
    EXPECT_EQ(config.wheels[i].y_m, expected_y[i]);
    EXPECT_EQ(config.wheels[i].beta_rad, 0.0);
    EXPECT_NEAR(config.wheels[i].gamma_rad, expected_gamma_deg[i] * test_support::kRadPerDeg, 1e-15);
    EXPECT_EQ(config.wheels[i].radius_m, r);
  }

  // Paper eq. 27, twist ordered (wz, vx, vy).
  Eigen::Matrix<double, 4, 3> eq27;
  eq27 << -l - w, 1, -1,
           l + w, 1,  1,
           l + w, 1, -1,
          -l - w, 1,  1;
  eq27 /= r;

  const ChassisKinematics kin(config.wheels);
  ASSERT_EQ(kin.H().rows(), 4);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(kin.H()(i, j), eq27(i, j), 1e-12) << "H(0) row " << i + 1 << ", column " << j;
    }
  }
}

// Paper, section 3: "to move in the direction +X_b all wheels must drive
// forward at the same speed".
TEST(InverseKinematics, ForwardDrivesEveryWheelForwardAtTheSameSpeed) {
  const ChassisKinematics kin = PaperKinematics();
  const WheelVector u = kin.Inverse({.wz_rad_s = 0.0, .vx_m_s = 1.0, .vy_m_s = 0.0});
  const double r = kin.wheels()[0].radius_m;
  for (Eigen::Index i = 0; i < u.size(); ++i) EXPECT_NEAR(u[i], 1.0 / r, 1e-12) << kin.wheels()[static_cast<std::size_t>(i)].name;
}

// "... to move in the direction +Y_b, wheels 1 and 3 must drive backward and
// wheels 2 and 4 drive forward at the same speed".
TEST(InverseKinematics, StrafeLeftTurnsWheels1And3BackwardAnd2And4Forward) {
  const ChassisKinematics kin = PaperKinematics();
  const WheelVector u = kin.Inverse({.wz_rad_s = 0.0, .vx_m_s = 0.0, .vy_m_s = 1.0});
  const double speed = 1.0 / kin.wheels()[0].radius_m;
  EXPECT_NEAR(U(u, kWheel1), -speed, 1e-12);
  EXPECT_NEAR(U(u, kWheel3), -speed, 1e-12);
  EXPECT_NEAR(U(u, kWheel2), speed, 1e-12);
  EXPECT_NEAR(U(u, kWheel4), speed, 1e-12);
}

// "... to rotate in the counter-clockwise direction, wheels 1 and 4 drive
// backward, and wheels 2 and 3 drive forward at the same speed".
TEST(InverseKinematics, CounterClockwiseTurnsWheels1And4BackwardAnd2And3Forward) {
  const ChassisKinematics kin = PaperKinematics();
  const WheelVector u = kin.Inverse({.wz_rad_s = 1.0, .vx_m_s = 0.0, .vy_m_s = 0.0});
  const WheelSpec& w1 = kin.wheels()[0];
  const double speed = (w1.x_m + w1.y_m) / w1.radius_m;  // (l + w) / r
  EXPECT_NEAR(U(u, kWheel1), -speed, 1e-12);
  EXPECT_NEAR(U(u, kWheel4), -speed, 1e-12);
  EXPECT_NEAR(U(u, kWheel2), speed, 1e-12);
  EXPECT_NEAR(U(u, kWheel3), speed, 1e-12);
}

TEST(ForwardKinematics, InvertsInverseKinematicsOnEveryPresetForRandomTwists) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path + ", seed " + std::to_string(kSeed));
    const ChassisKinematics kin(LoadConfigFile(path).wheels);
    std::mt19937_64 rng(kSeed);
    std::uniform_real_distribution<double> wz(-5.0, 5.0);
    std::uniform_real_distribution<double> v(-2.0, 2.0);
    for (int trial = 0; trial < 1000; ++trial) {
      const BodyTwist twist{wz(rng), v(rng), v(rng)};
      const ForwardResult fk = kin.Forward(kin.Inverse(twist));
      ASSERT_NEAR(fk.twist.wz_rad_s, twist.wz_rad_s, 1e-12) << "trial " << trial;
      ASSERT_NEAR(fk.twist.vx_m_s, twist.vx_m_s, 1e-12) << "trial " << trial;
      ASSERT_NEAR(fk.twist.vy_m_s, twist.vy_m_s, 1e-12) << "trial " << trial;
      // IK output is always a consistent set: nothing is left over.
      ASSERT_EQ(fk.residual.size(), static_cast<Eigen::Index>(kin.wheel_count()));
      ASSERT_LT(fk.residual.norm(), 1e-10) << "trial " << trial;
    }
  }
}

TEST(ForwardKinematics, FIsTheLeftInverseOfH) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const ChassisKinematics kin(LoadConfigFile(path).wheels);
    const Eigen::Matrix3d FH = kin.F() * kin.H();
    EXPECT_TRUE(FH.isApprox(Eigen::Matrix3d::Identity(), 1e-12)) << FH;
  }
}

// The paper's eq. 27 rows satisfy h1 + h2 = h3 + h4, so a realisable set has
// u1 + u2 = u3 + u4; anything else means a wheel slips.
TEST(ForwardKinematics, PaperConsistentSetHasZeroResidual) {
  const ChassisKinematics kin = PaperKinematics();
  WheelVector u(4);
  u << 3.0, 5.0, 7.0, 1.0;  // 3 + 5 == 7 + 1
  const ForwardResult fk = kin.Forward(u);
  EXPECT_LT(fk.residual.norm(), 1e-12);
  EXPECT_LT((kin.Inverse(fk.twist) - u).norm(), 1e-12);
}

TEST(ForwardKinematics, PaperInconsistentSetHasTheSlipAsResidual) {
  const ChassisKinematics kin = PaperKinematics();
  WheelVector u(4);
  u << 1.0, 0.0, 0.0, 0.0;  // u1 + u2 = 1 but u3 + u4 = 0
  const ForwardResult fk = kin.Forward(u);
  // The left null space of H(0) is spanned by n = (1, 1, -1, -1): the residual
  // is the projection of u onto it, (n.u / |n|^2) n = (1, 1, -1, -1) / 4.
  WheelVector expected(4);
  expected << 0.25, 0.25, -0.25, -0.25;
  EXPECT_LT((fk.residual - expected).norm(), 1e-12) << fk.residual.transpose();
  EXPECT_GT(fk.residual.norm(), 0.4);
  // What is left after removing the slip is realisable.
  EXPECT_LT((kin.Inverse(fk.twist) - (u - fk.residual)).norm(), 1e-12);
}

TEST(InverseKinematics, WorldFrameAtHeadingMatchesBodyFrameOfTheRotatedTwist) {
  const ChassisKinematics kin = PaperKinematics();
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> any(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE("seed " + std::to_string(kSeed) + ", trial " + std::to_string(trial));
    const BodyTwist twist_B{any(rng), any(rng), any(rng)};
    const double phi_rad = any(rng);
    const WorldTwist twist_W = BodyToWorld(twist_B, phi_rad);
    EXPECT_LT((kin.InverseWorld(twist_W, phi_rad) - kin.Inverse(twist_B)).norm(), 1e-11);
    // H(phi) q_dot is the same thing written as one matrix (paper eq. 13).
    EXPECT_LT((kin.H(phi_rad) * twist_W.AsVector() - kin.Inverse(twist_B)).norm(), 1e-11);
  }
}

TEST(ChassisKinematics, HOfPhiMatchesEquation12Columns) {
  const ChassisKinematics kin = PaperKinematics();
  const double phi_rad = 0.7;
  const HMatrix Hphi = kin.H(phi_rad);
  for (std::size_t i = 0; i < kin.wheel_count(); ++i) {
    const WheelSpec& w = kin.wheels()[i];
    const double k = 1.0 / (w.radius_m * std::cos(w.gamma_rad));
    const double bg = w.beta_rad + w.gamma_rad;
    const auto row = static_cast<Eigen::Index>(i);
    EXPECT_NEAR(Hphi(row, 0), k * (w.x_m * std::sin(bg) - w.y_m * std::cos(bg)), 1e-12) << w.name;
    EXPECT_NEAR(Hphi(row, 1), k * std::cos(bg + phi_rad), 1e-12) << w.name;
    EXPECT_NEAR(Hphi(row, 2), k * std::sin(bg + phi_rad), 1e-12) << w.name;
  }
  EXPECT_TRUE(kin.H(0.0).isApprox(kin.H(), 1e-15));
}

TEST(ChassisKinematics, ExposesNamesAndLimitsInConfigOrder) {
  const ChassisKinematics kin = PaperKinematics();
  ASSERT_EQ(kin.wheel_count(), 4U);
  EXPECT_EQ(kin.wheel_name(kWheel1), "front_left");
  EXPECT_EQ(kin.wheel_name(kWheel2), "front_right");
  EXPECT_EQ(kin.wheel_name(kWheel3), "rear_right");
  EXPECT_EQ(kin.wheel_name(kWheel4), "rear_left");
  for (Eigen::Index i = 0; i < 4; ++i) EXPECT_EQ(kin.max_wheel_speed_rad_s()[i], 30.0);
}

TEST(ChassisKinematics, KiwiOmniRowsAreTangentialDriveOnly) {
  const ChassisKinematics kin(LoadConfigFile(PresetPath("kiwi_omni.json")).wheels);
  ASSERT_EQ(kin.wheel_count(), 3U);
  // Plain omni wheels (gamma = 0) driving tangentially at distance d from the
  // centre: h_i = 1/r (d, -sin(theta_i), cos(theta_i)), theta_i the position angle.
  const double r = 0.03;
  const double d = 0.15;
  const double theta_deg[] = {0.0, 120.0, 240.0};
  for (int i = 0; i < 3; ++i) {
    const double th = theta_deg[i] * test_support::kRadPerDeg;
    EXPECT_NEAR(kin.H()(i, 0), d / r, 1e-4) << "wheel " << i;  // positions are rounded to 1 um
    EXPECT_NEAR(kin.H()(i, 1), -std::sin(th) / r, 1e-12) << "wheel " << i;
    EXPECT_NEAR(kin.H()(i, 2), std::cos(th) / r, 1e-12) << "wheel " << i;
  }
}

}  // namespace
}  // namespace mecanumd
