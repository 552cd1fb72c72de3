// ValidateLayout and LayoutError (core/kinematics/wheel_geometry.hpp).

#include "core/kinematics/wheel_geometry.hpp"

#include "core/kinematics/kinematics.hpp"
#include "tests/core/kinematics/test_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace mecanumd {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using test_support::kRadPerDeg;
using test_support::PaperLayout;

std::vector<WheelSpec> Paper() { return PaperLayout(0.25, 0.20, 0.05, 30.0); }

// Runs ValidateLayout and returns the error it throws (fails the test if none).
LayoutError ErrorOf(const std::vector<WheelSpec>& wheels) {
  try {
    ValidateLayout(wheels);
  } catch (const LayoutError& e) {
    return e;
  }
  ADD_FAILURE() << "ValidateLayout accepted the layout";
  return LayoutError(-2, "", "");
}

TEST(ValidateLayout, AcceptsThePaperLayout) {
  EXPECT_NO_THROW(ValidateLayout(Paper()));
  EXPECT_NO_THROW(ChassisKinematics{Paper()});
}

// Paper, section 3: if all driving and free-sliding directions are aligned,
// "the rank H(0) would be 2 ... no way to generate a translational motion in
// the sliding direction". Four wheels with gamma = 0 and beta = 0 all drive
// along x, so nothing can drive y.
TEST(ValidateLayout, RejectsRank2LayoutNamingTheRank) {
  std::vector<WheelSpec> wheels = Paper();
  for (WheelSpec& w : wheels) {
    w.beta_rad = 0.0;
    w.gamma_rad = 0.0;
  }
  const LayoutError e = ErrorOf(wheels);
  EXPECT_EQ(e.wheel_index, -1);
  EXPECT_EQ(e.field, "wheels");
  EXPECT_THAT(e.what(), AllOf(HasSubstr("rank 2"), HasSubstr("needs 3")));
  // It names the twist the wheels cannot see: pure vy.
  EXPECT_THAT(e.what(), HasSubstr("(wz, vx, vy) = (0, 0, 1)"));
  EXPECT_THROW(ChassisKinematics{wheels}, LayoutError);
}

TEST(ValidateLayout, RejectsGammaOutOfRangeNamingWheelAndRule) {
  std::vector<WheelSpec> wheels = Paper();
  wheels[2].gamma_rad = 91.0 * kRadPerDeg;
  const LayoutError e = ErrorOf(wheels);
  EXPECT_EQ(e.wheel_index, 2);
  EXPECT_EQ(e.field, "gamma_deg");
  EXPECT_STREQ(e.what(), "wheels[2] (rear_right): gamma_deg: must be between -89 and 89 (got 91)");
}

TEST(ValidateLayout, AcceptsGammaAtPlusAndMinus89Degrees) {
  std::vector<WheelSpec> wheels = Paper();
  wheels[0].gamma_rad = -89.0 * kRadPerDeg;
  wheels[1].gamma_rad = 89.0 * kRadPerDeg;
  EXPECT_NO_THROW(ValidateLayout(wheels));
}

TEST(ValidateLayout, RejectsZeroRadiusNamingWheelAndRule) {
  std::vector<WheelSpec> wheels = Paper();
  wheels[1].radius_m = 0.0;
  const LayoutError e = ErrorOf(wheels);
  EXPECT_EQ(e.wheel_index, 1);
  EXPECT_EQ(e.field, "radius_m");
  EXPECT_STREQ(e.what(), "wheels[1] (front_right): radius_m: must be > 0 (got 0)");
}

TEST(ValidateLayout, RejectsNonPositiveSpeedLimitNamingWheelAndRule) {
  std::vector<WheelSpec> wheels = Paper();
  wheels[3].max_wheel_speed_rad_s = -1.0;
  const LayoutError e = ErrorOf(wheels);
  EXPECT_EQ(e.wheel_index, 3);
  EXPECT_STREQ(e.what(), "wheels[3] (rear_left): max_wheel_speed_rad_s: must be > 0 (got -1)");
}

TEST(ValidateLayout, RejectsDuplicateNamesNamingTheSecondWheel) {
  std::vector<WheelSpec> wheels = Paper();
  wheels[3].name = "front_left";
  const LayoutError e = ErrorOf(wheels);
  EXPECT_EQ(e.wheel_index, 3);
  EXPECT_EQ(e.field, "name");
  EXPECT_THAT(e.what(), AllOf(HasSubstr("wheels[3] (front_left)"), HasSubstr("must be unique"),
                              HasSubstr("\"front_left\" is used twice")));
}

TEST(ValidateLayout, RejectsEmptyName) {
  std::vector<WheelSpec> wheels = Paper();
  wheels[0].name.clear();
  const LayoutError e = ErrorOf(wheels);
  EXPECT_EQ(e.wheel_index, 0);
  EXPECT_STREQ(e.what(), "wheels[0]: name: must not be empty");
}

TEST(ValidateLayout, RejectsNaNNamingWheelAndField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    double WheelSpec::*field;
    const char* name;
  };
  const Case cases[] = {{&WheelSpec::x_m, "x_m"},           {&WheelSpec::y_m, "y_m"},
                        {&WheelSpec::beta_rad, "beta_deg"}, {&WheelSpec::gamma_rad, "gamma_deg"},
                        {&WheelSpec::radius_m, "radius_m"}, {&WheelSpec::max_wheel_speed_rad_s, "max_wheel_speed_rad_s"}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::vector<WheelSpec> wheels = Paper();
    wheels[1].*c.field = nan;
    const LayoutError e = ErrorOf(wheels);
    EXPECT_EQ(e.wheel_index, 1);
    EXPECT_EQ(e.field, c.name);
    EXPECT_EQ(std::string(e.what()), std::string("wheels[1] (front_right): ") + c.name + ": must be a finite number");
  }
}

TEST(ValidateLayout, RejectsInfinityAsNotFinite) {
  std::vector<WheelSpec> wheels = Paper();
  wheels[0].x_m = std::numeric_limits<double>::infinity();
  EXPECT_THAT(ErrorOf(wheels).what(), HasSubstr("x_m: must be a finite number"));
}

TEST(ValidateLayout, RejectsTooFewWheelsGivingTheCount) {
  std::vector<WheelSpec> wheels = Paper();
  wheels.resize(2);
  const LayoutError e = ErrorOf(wheels);
  EXPECT_EQ(e.wheel_index, -1);
  EXPECT_STREQ(e.what(), "wheels: must list between 3 and 8 wheels (got 2)");
}

TEST(ValidateLayout, RejectsTooManyWheelsGivingTheCount) {
  std::vector<WheelSpec> wheels = Paper();
  for (int i = 0; i < 5; ++i) {
    WheelSpec extra = wheels[static_cast<std::size_t>(i % 4)];
    extra.name += "_" + std::to_string(i);
    wheels.push_back(extra);
  }
  ASSERT_EQ(wheels.size(), 9U);
  EXPECT_STREQ(ErrorOf(wheels).what(), "wheels: must list between 3 and 8 wheels (got 9)");
}

TEST(ValidateLayout, AcceptsEightWheels) {
  std::vector<WheelSpec> wheels = Paper();
  for (int i = 0; i < 4; ++i) {
    WheelSpec extra = wheels[static_cast<std::size_t>(i)];
    extra.name += "_outer";
    extra.x_m *= 2.0;
    wheels.push_back(extra);
  }
  EXPECT_NO_THROW(ChassisKinematics{wheels});
}

}  // namespace
}  // namespace mecanumd
