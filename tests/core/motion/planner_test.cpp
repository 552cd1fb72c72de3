// core/motion: paths through waypoints, the time-optimal speed profile
// (checked against an independent brute-force forward-backward integration on
// a much finer grid), the sampled trajectory (every sample within every wheel
// limit) and the refusals.

#include "core/config/config_json.hpp"
#include "core/kinematics/kinematics.hpp"
#include "core/kinematics/odometry.hpp"
#include "core/motion/planner.hpp"
#include "core/motion/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace mecanumd::motion {
namespace {

constexpr double kPi = std::numbers::pi;

struct Robot {
  RobotConfig config = LoadConfigFile(std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json");
  ChassisKinematics kinematics{config.wheels};
  WheelVector speed = kinematics.max_wheel_speed_rad_s();
  WheelVector accel = [this] {
    WheelVector a(static_cast<Eigen::Index>(config.wheel_limits.size()));
    for (std::size_t i = 0; i < config.wheel_limits.size(); ++i) a[static_cast<Eigen::Index>(i)] = config.wheel_limits[i].max_accel_rad_s2;
    return a;
  }();
  [[nodiscard]] WheelLimitSet Limits(double scale = 1.0) const { return ScaledLimits(speed, accel, scale); }
};

PathRequest Waypoints(std::vector<Waypoint> w, HeadingMode heading = HeadingMode::kFixed, double tolerance = 0.05) {
  PathRequest r;
  r.waypoints = std::move(w);
  r.heading = heading;
  r.corner_tolerance_m = tolerance;
  return r;
}

PathRequest Square(double side_m) {
  return Waypoints({{side_m, 0, {}}, {side_m, side_m, {}}, {0, side_m, {}}, {0, 0, {}}});
}

PathRequest FigureEight(double radius_m, int points) {
  // Lemniscate of Gerono through the origin: x = R sin t, y = R sin t cos t.
  std::vector<Waypoint> w;
  for (int i = 1; i <= points; ++i) {
    const double t = 2 * kPi * i / points;
    w.push_back({radius_m * std::sin(t), radius_m * std::sin(t) * std::cos(t), {}});
  }
  return Waypoints(std::move(w), HeadingMode::kPath, 0.05);
}

// ---- Independent reference: brute force on a fine grid ----
// u = H(phi) q' s_dot comes from ChassisKinematics::H(phi) (not the planner's
// WheelRows), d/ds(H q') by central differences, the accel-feasible maximum of
// s_dot^2 by bisection, then the classic forward (max accel) and backward (max
// decel) integrations, and the pointwise minimum.
double BruteForceDuration(const ChassisKinematics& kin, const Path& path, const WheelLimitSet& lim, std::size_t n) {
  const double L = path.length();
  const auto m = static_cast<Eigen::Index>(kin.wheel_count());
  std::vector<double> s(n + 1);
  for (std::size_t k = 0; k <= n; ++k) s[k] = L * static_cast<double>(k) / static_cast<double>(n);
  auto hq = [&](double si) {
    const PathPoint p = path.Eval(si);
    const WheelVector u = kin.H(p.q[0]) * p.dq;
    return u;
  };
  std::vector<WheelVector> A(n + 1), B(n + 1);
  const double h = L * 1e-6;
  for (std::size_t k = 0; k <= n; ++k) {
    A[k] = hq(s[k]);
    const double lo = std::max(0.0, s[k] - h), hi = std::min(L, s[k] + h);
    B[k] = (hq(hi) - hq(lo)) / (hi - lo);
  }
  // a-interval allowed at point k with s_dot^2 = x.
  auto a_range = [&](std::size_t k, double x, double& a_lo, double& a_hi) {
    a_lo = -1e300;
    a_hi = 1e300;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (std::abs(A[k][i]) < 1e-12) continue;
      const double e1 = (lim.max_accel_rad_s2[i] - B[k][i] * x) / A[k][i];
      const double e2 = (-lim.max_accel_rad_s2[i] - B[k][i] * x) / A[k][i];
      a_hi = std::min(a_hi, std::max(e1, e2));
      a_lo = std::max(a_lo, std::min(e1, e2));
    }
  };
  std::vector<double> cap(n + 1);
  for (std::size_t k = 0; k <= n; ++k) {
    double c = 1e6;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (std::abs(A[k][i]) > 1e-12) c = std::min(c, std::pow(lim.max_speed_rad_s[i] / A[k][i], 2));
    }
    double lo = 0, hi = c, a0, a1;
    a_range(k, c, a0, a1);
    if (a0 > a1) {
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        a_range(k, mid, a0, a1);
        (a0 <= a1 ? lo : hi) = mid;
      }
      c = lo;
    }
    cap[k] = c;
  }
  cap[0] = cap[n] = 0.0;
  for (double sp : path.stop_points()) cap[static_cast<std::size_t>(std::lround(sp / L * static_cast<double>(n)))] = 0.0;

  std::vector<double> fwd(n + 1, 0.0), bwd(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    double a0, a1;
    a_range(k, fwd[k], a0, a1);
    fwd[k + 1] = std::clamp(fwd[k] + 2 * (s[k + 1] - s[k]) * a1, 0.0, cap[k + 1]);
  }
  for (std::size_t k = n; k-- > 0;) {
    double a0, a1;
    a_range(k + 1, bwd[k + 1], a0, a1);
    bwd[k] = std::clamp(bwd[k + 1] - 2 * (s[k + 1] - s[k]) * a0, 0.0, cap[k]);
  }
  double t = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double v0 = std::sqrt(std::min(fwd[k], bwd[k])), v1 = std::sqrt(std::min(fwd[k + 1], bwd[k + 1]));
    t += 2 * (s[k + 1] - s[k]) / (v0 + v1);
  }
  return t;
}

struct Worst {
  double speed_ratio{0.0};
  double accel_ratio{0.0};
};

// Every sample's wheel speeds u = H(phi) q_dot and their change per period.
Worst CheckSamples(const ChassisKinematics& kin, const Trajectory& traj, const WheelLimitSet& lim) {
  Worst w;
  WheelVector prev = WheelVector::Zero(static_cast<Eigen::Index>(kin.wheel_count()));
  for (std::size_t k = 0; k < traj.size(); ++k) {
    const TrajectorySample& smp = traj.at(k);
    const WheelVector u = kin.InverseWorld(smp.twist_W, smp.pose_W.theta_rad);
    for (Eigen::Index i = 0; i < u.size(); ++i) {
      w.speed_ratio = std::max(w.speed_ratio, std::abs(u[i]) / lim.max_speed_rad_s[i]);
      if (k > 0) w.accel_ratio = std::max(w.accel_ratio, std::abs(u[i] - prev[i]) / traj.period_s() / lim.max_accel_rad_s2[i]);
    }
    prev = u;
  }
  return w;
}

void ExpectOptimalAndWithinLimits(const PathRequest& request, Pose2d start = {}, double scale = 1.0) {
  const Robot robot;
  const WheelLimitSet lim = robot.Limits(scale);
  const Plan plan = MakePlan(robot.kinematics, lim, start, request);
  const double reference = BruteForceDuration(robot.kinematics, plan.path, lim, 100000);
  EXPECT_NEAR(plan.duration_s(), reference, 0.02 * reference) << "planned " << plan.duration_s() << " s, brute force " << reference << " s";
  // Time-optimal: the profile rides a limit somewhere between the stops.
  double max_ratio = 0.0;
  for (double r : plan.profile.limit_ratio) max_ratio = std::max(max_ratio, r);
  EXPECT_GT(max_ratio, 0.99);

  Trajectory traj(1 << 17);
  traj.Fill(plan.path, plan.profile, 1e-3);
  const Worst w = CheckSamples(robot.kinematics, traj, lim);
  // The planner enforces the limits at each grid point, each interval's
  // midpoint (speed) and both interval ends (accel); a 1 kHz sample in
  // between may pass a limit by a hair (the loop's saturation and ramp then
  // hold the hard limit): 0.1 % speed, 1 % accel (finite difference).
  EXPECT_LE(w.speed_ratio, 1.001);
  EXPECT_LE(w.accel_ratio, 1.01);
  // Starts and ends at rest, on the goal.
  const TrajectorySample& first = traj.at(0);
  const TrajectorySample& last = traj.at(traj.size() - 1);
  EXPECT_EQ(first.twist_W, WorldTwist{});
  EXPECT_EQ(last.twist_W, WorldTwist{});
  EXPECT_NEAR(first.pose_W.x_m, start.x_m, 1e-12);
  EXPECT_NEAR(last.pose_W.x_m, request.waypoints.back().x_m, 1e-9);
  EXPECT_NEAR(last.pose_W.y_m, request.waypoints.back().y_m, 1e-9);
  EXPECT_NEAR(traj.duration_s(), plan.duration_s(), 1e-12);
}

TEST(Planner, StraightLineMatchesBruteForce) { ExpectOptimalAndWithinLimits(GotoRequest(2.0, 0.0, 0.0)); }

TEST(Planner, StraightLineHasTheClosedForm) {
  // Along x every wheel turns at v/r: trapezoid with umax = 30 rad/s (1.5 m/s)
  // and amax = 60 rad/s^2 (3 m/s^2): 2 m takes 2/1.5 + 1.5/3 = 1.8333 s.
  const Robot robot;
  const Plan plan = MakePlan(robot.kinematics, robot.Limits(), {}, GotoRequest(2.0, 0.0, 0.0));
  EXPECT_NEAR(plan.duration_s(), 2.0 / 1.5 + 1.5 / 3.0, 2e-3);
}

TEST(Planner, SquareMatchesBruteForce) { ExpectOptimalAndWithinLimits(Square(1.0)); }
TEST(Planner, SquareAtHalfSpeedScale) { ExpectOptimalAndWithinLimits(Square(1.0), {}, 0.5); }
TEST(Planner, FigureEightMatchesBruteForce) { ExpectOptimalAndWithinLimits(FigureEight(1.0, 16)); }
TEST(Planner, StrafeWhileTurningMatchesBruteForce) {
  ExpectOptimalAndWithinLimits(GotoRequest(0.0, 1.5, kPi), Pose2d{0.0, 0.0, 0.0});
}
TEST(Planner, TurnInPlaceMatchesBruteForce) { ExpectOptimalAndWithinLimits(GotoRequest(0.3, 0.2, 2.0), Pose2d{0.3, 0.2, -1.0}); }
TEST(Planner, WaypointHeadingsMatchBruteForce) {
  ExpectOptimalAndWithinLimits(Waypoints({{1, 0, 0.5}, {1, 1, {}}, {0, 1, -2.5}}, HeadingMode::kWaypoints));
}
TEST(Planner, SharpCornersStopAndMatchBruteForce) {
  const PathRequest r = Waypoints({{1, 0, {}}, {1, 1, {}}}, HeadingMode::kPath, 0.0);
  ExpectOptimalAndWithinLimits(r);
  const Robot robot;
  const Plan plan = MakePlan(robot.kinematics, robot.Limits(), {}, r);
  ASSERT_FALSE(plan.path.stop_points().empty());
}

TEST(Path, BlendedCornersStayWithinToleranceAndKeepTheTangent) {
  const double tol = 0.05;
  const PathRequest square = Square(1.0);
  const Path path = Path::Build({}, square);
  ASSERT_EQ(path.waypoint_s().size(), 4u);
  EXPECT_TRUE(path.stop_points().empty());
  for (std::size_t i = 0; i < 3; ++i) {
    const PathPoint p = path.Eval(path.waypoint_s()[i]);
    const Waypoint& w = square.waypoints[i];
    const double d = std::hypot(p.q[1] - w.x_m, p.q[2] - w.y_m);
    EXPECT_LE(d, tol + 1e-9);
    EXPECT_GT(d, 0.5 * tol);  // a real blend, not a stop at the corner
  }
  // Tangent and position continuous at every junction.
  for (double b : path.breakpoints()) {
    const PathPoint l = path.Eval(b, true), r = path.Eval(b, false);
    EXPECT_LT((l.q - r.q).norm(), 1e-9) << b;
    EXPECT_LT((l.dq - r.dq).norm(), 1e-9) << b;
  }
}

TEST(Path, HeadingModes) {
  const Pose2d start{0, 0, 0.3};
  const Path fixed = Path::Build(start, Waypoints({{1, 1, {}}, {2, 0, {}}}, HeadingMode::kFixed));
  for (double s = 0; s <= fixed.length(); s += 0.01) EXPECT_DOUBLE_EQ(fixed.Eval(s).q[0], 0.3);

  const Path along = Path::Build(start, Waypoints({{1, 0, {}}, {1, 1, {}}}, HeadingMode::kPath));
  EXPECT_NEAR(along.Eval(along.length()).q[0], kPi / 2, 1e-12);
  EXPECT_NEAR(along.Eval(0.0).q[0], 0.3, 1e-12);

  const Path way = Path::Build(start, Waypoints({{1, 0, 1.0}, {2, 0, -3.0}}, HeadingMode::kWaypoints));
  EXPECT_NEAR(way.Eval(way.waypoint_s()[0]).q[0], 1.0, 1e-12);
  // -3.0 is reached the short way round from 1.0: 1.0 + wrap(-4.0).
  EXPECT_NEAR(way.Eval(way.length()).q[0], 1.0 + WrapAngle(-4.0), 1e-12);
  // C1 heading: no jump of phi' anywhere.
  for (double b : way.breakpoints()) EXPECT_NEAR(way.Eval(b, true).dq[0], way.Eval(b, false).dq[0], 1e-9);
}

TEST(Trajectory, SampleInterpolatesAndClamps) {
  const Robot robot;
  const Plan plan = MakePlan(robot.kinematics, robot.Limits(), {}, GotoRequest(1.0, 0.0, 0.0));
  Trajectory traj(4096);
  traj.Fill(plan.path, plan.profile, 0.01);
  EXPECT_EQ(traj.Sample(-1.0).pose_W, traj.at(0).pose_W);
  EXPECT_EQ(traj.Sample(1e9).pose_W, traj.at(traj.size() - 1).pose_W);
  const TrajectorySample mid = traj.Sample(0.015);
  EXPECT_NEAR(mid.pose_W.x_m, 0.5 * (traj.at(1).pose_W.x_m + traj.at(2).pose_W.x_m), 1e-12);
}

TEST(Trajectory, RefusesAPlanLongerThanItsCapacity) {
  const Robot robot;
  const Plan plan = MakePlan(robot.kinematics, robot.Limits(), {}, GotoRequest(10.0, 0.0, 0.0));
  Trajectory small(100);
  try {
    small.Fill(plan.path, plan.profile, 1e-3);
    FAIL() << "expected plan_too_long";
  } catch (const MotionError& e) {
    EXPECT_EQ(e.code(), "plan_too_long");
  }
}

void ExpectRefused(const PathRequest& r, const std::string& code, const std::string& field, Pose2d start = {}) {
  const Robot robot;
  try {
    (void)MakePlan(robot.kinematics, robot.Limits(), start, r);
    FAIL() << "expected " << code;
  } catch (const MotionError& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    if (!field.empty()) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

TEST(Refusal, NonFinite) {
  ExpectRefused(Waypoints({{1, 0, {}}, {NAN, 1, {}}}), "not_finite", "waypoints/1/x_m");
  ExpectRefused(Waypoints({{1, INFINITY, {}}}), "not_finite", "waypoints/0/y_m");
  ExpectRefused(Waypoints({{1, 0, NAN}}, HeadingMode::kWaypoints), "not_finite", "waypoints/0/theta_rad");
  ExpectRefused(Waypoints({{1, 0, {}}}, HeadingMode::kFixed, NAN), "out_of_range", "corner_tolerance_m");
}

TEST(Refusal, TooManyWaypoints) {
  std::vector<Waypoint> w;
  for (std::size_t i = 0; i <= kMaxWaypoints; ++i) w.push_back({static_cast<double>(i + 1), 0, {}});
  ExpectRefused(Waypoints(w), "too_many_waypoints", "waypoints");
}

TEST(Refusal, ZeroLengthAndNoRotation) {
  ExpectRefused(GotoRequest(0.5, 0.5, 1.0), "zero_length", "waypoints", Pose2d{0.5, 0.5, 1.0});
  ExpectRefused(Waypoints({}), "missing_field", "waypoints");
  ExpectRefused(Waypoints({{1, 0, {}}, {1, 0, {}}}), "waypoint_too_close", "waypoints/1");
}

TEST(Refusal, ThetaOutsideWaypointHeading) {
  ExpectRefused(Waypoints({{1, 0, 0.5}}, HeadingMode::kPath), "not_allowed", "waypoints/0/theta_rad");
}

TEST(Refusal, SpeedScale) {
  for (double k : {0.0, -0.1, 1.5, static_cast<double>(NAN)}) {
    try {
      ValidateSpeedScale(k);
      FAIL() << k;
    } catch (const MotionError& e) {
      EXPECT_EQ(e.field(), "speed_scale");
    }
  }
  EXPECT_NO_THROW(ValidateSpeedScale(1.0));
}

}  // namespace
}  // namespace mecanumd::motion
