// Planned motion in the loop (stepping mode, simulated drive): closed-loop
// tracking to the goal, the peaks of the wheel commands within every limit,
// and the semantics: replace, twist refused unless preempt, stop, e-stop
// (clearing does not resume), a fault, the progress monitor, slot reuse.

#include "loop_test_support.hpp"

#include "core/kinematics/odometry.hpp"
#include "core/loop/plan_submit.hpp"
#include "core/motion/planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace mecanumd::testing {
namespace {

constexpr double kDt = 1e-3;  // the paper preset runs at 1 kHz

struct Rig {
  RobotConfig config = PaperConfig();
  LoopOnSim sim = MakeLoopOnSim(config);
  ControlLoop& loop = *sim.loop;
  Rig() { loop.Start(); }

  motion::WheelLimitSet Limits(double scale = 0.9) {
    const auto m = static_cast<Eigen::Index>(config.wheels.size());
    WheelVector speed(m), accel(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      speed[i] = config.wheels[static_cast<std::size_t>(i)].max_wheel_speed_rad_s;
      accel[i] = config.wheel_limits[static_cast<std::size_t>(i)].max_accel_rad_s2;
    }
    return motion::ScaledLimits(speed, accel, scale);
  }
  std::uint64_t Plan(const motion::PathRequest& request, PlanKind kind = PlanKind::kPath) {
    const motion::Plan plan = motion::MakePlan(loop.kinematics(), Limits(), loop.ReadTelemetry().pose, request);
    const SubmitPlanResult r = SubmitPlan(loop, plan, kind, 0);
    EXPECT_EQ(r.status, SubmitPlanStatus::kSubmitted);
    return r.plan_id;
  }
  Telemetry Run(double seconds) {
    for (int i = 0; i < static_cast<int>(seconds / kDt); ++i) loop.Step(kDt);
    return loop.ReadTelemetry();
  }
  // Steps until the plan is no longer running or settling (at most `limit_s`).
  Telemetry RunPlan(double limit_s) {
    Telemetry t = loop.ReadTelemetry();
    for (int i = 0; i < static_cast<int>(limit_s / kDt); ++i) {
      loop.Step(kDt);
      t = loop.ReadTelemetry();
      if (t.plan.state != PlanState::kRunning && t.plan.state != PlanState::kSettling) break;
    }
    return t;
  }
};

TEST(PlanTracking, GotoReachesTheGoalWithinEveryLimit) {
  Rig rig;
  const std::uint64_t id = rig.Plan(motion::GotoRequest(1.0, 0.5, 1.2), PlanKind::kGoto);
  rig.loop.Step(kDt);
  Telemetry t = rig.loop.ReadTelemetry();
  EXPECT_EQ(t.plan.id, id);
  EXPECT_EQ(t.plan.state, PlanState::kRunning);
  EXPECT_EQ(t.command_kind, ActiveCommand::kPlan);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_GT(t.plan.duration_s, 0.5);

  t = rig.RunPlan(10.0);
  EXPECT_EQ(t.plan.state, PlanState::kCompleted);
  EXPECT_EQ(t.plan.end_reason, Reason::kPlanCompleted);
  EXPECT_EQ(t.reason, Reason::kPlanCompleted);
  EXPECT_NEAR(t.pose.x_m, 1.0, 0.01);
  EXPECT_NEAR(t.pose.y_m, 0.5, 0.01);
  EXPECT_NEAR(WrapAngle(t.pose.theta_rad - 1.2), 0.0, 0.01);
  EXPECT_LT(t.plan.max_error_xy_m, 0.02);
  EXPECT_LE(t.plan.peak_command_speed_ratio, 1.0 + 1e-9);
  EXPECT_LE(t.plan.peak_command_accel_ratio, 1.0 + 1e-9);
  EXPECT_GT(t.plan.peak_command_speed_ratio, 0.8);  // it did drive near the limits
  // Longer than the watchdog, and the watchdog did not stop it.
  EXPECT_GT(t.plan.elapsed_s, rig.config.limits.watchdog_s);
  t = rig.Run(0.5);
  EXPECT_EQ(t.mode, Mode::kIdle);
}

TEST(PlanTracking, SquareIsFollowedWithinTwoCentimetres) {
  Rig rig;
  motion::PathRequest r;
  r.waypoints = {{1, 0, {}}, {1, 1, {}}, {0, 1, {}}, {0, 0, {}}};
  r.heading = motion::HeadingMode::kFixed;
  rig.Plan(r);
  const Telemetry t = rig.RunPlan(20.0);
  EXPECT_EQ(t.plan.state, PlanState::kCompleted);
  EXPECT_LT(t.plan.max_error_xy_m, 0.02);
  EXPECT_LT(t.plan.max_error_theta_rad, 0.02);
}

TEST(PlanTracking, FigureEightFacingAlongThePathIsFollowedWithinTwoCentimetres) {
  Rig rig;
  motion::PathRequest r;
  r.heading = motion::HeadingMode::kPath;
  for (int i = 1; i <= 16; ++i) {
    const double t = 2 * std::numbers::pi * i / 16;
    r.waypoints.push_back({std::sin(t), std::sin(t) * std::cos(t), {}});
  }
  rig.Plan(r);
  const Telemetry t = rig.RunPlan(30.0);
  EXPECT_EQ(t.plan.state, PlanState::kCompleted);
  EXPECT_LT(t.plan.max_error_xy_m, 0.02);
  EXPECT_LT(t.plan.max_error_theta_rad, 0.05);
  EXPECT_LE(t.plan.peak_command_speed_ratio, 1.0 + 1e-9);
  EXPECT_LE(t.plan.peak_command_accel_ratio, 1.0 + 1e-9);
}

TEST(PlanTracking, TwistIsRefusedDuringAPlanUnlessItPreempts) {
  Rig rig;
  rig.Plan(motion::GotoRequest(2.0, 0.0, 0.0));
  rig.Run(0.2);
  const std::uint64_t rejected = rig.loop.ReadTelemetry().rejected_commands;
  ASSERT_TRUE(rig.loop.TrySubmit(TwistCommand(0.1, 0, 0)));
  Telemetry t = rig.Run(0.01);
  EXPECT_EQ(t.rejected_commands, rejected + 1);
  EXPECT_EQ(t.plan.state, PlanState::kRunning);

  Command preempt = TwistCommand(0.1, 0, 0);
  preempt.preempt = true;
  ASSERT_TRUE(rig.loop.TrySubmit(preempt));
  t = rig.Run(0.01);
  EXPECT_EQ(t.plan.state, PlanState::kCancelled);
  EXPECT_EQ(t.plan.end_reason, Reason::kPlanPreempted);
  EXPECT_EQ(t.command_kind, ActiveCommand::kTwist);
}

TEST(PlanTracking, ANewPlanReplacesTheRunningOne) {
  Rig rig;
  const std::uint64_t first = rig.Plan(motion::GotoRequest(2.0, 0.0, 0.0));
  rig.Run(0.1);
  const std::uint64_t second = rig.Plan(motion::GotoRequest(0.2, 0.3, 0.0));
  Telemetry t = rig.Run(0.01);
  EXPECT_GT(second, first);
  EXPECT_EQ(t.plan.id, second);
  t = rig.RunPlan(10.0);
  EXPECT_EQ(t.plan.id, second);
  EXPECT_EQ(t.plan.state, PlanState::kCompleted);
}

TEST(PlanTracking, StopAndEStopCancelAndClearingDoesNotResume) {
  Rig rig;
  rig.Plan(motion::GotoRequest(2.0, 0.0, 0.0));
  rig.Run(0.3);
  ASSERT_TRUE(rig.loop.TrySubmit(SimpleCommand(CommandKind::kStop)));
  Telemetry t = rig.Run(1.0);
  EXPECT_EQ(t.plan.state, PlanState::kCancelled);
  EXPECT_EQ(t.plan.end_reason, Reason::kStopRequested);
  EXPECT_EQ(t.mode, Mode::kIdle);

  rig.Plan(motion::GotoRequest(2.0, 0.0, 0.0));
  rig.Run(0.3);
  ASSERT_TRUE(rig.loop.TrySubmit(SimpleCommand(CommandKind::kEStop)));
  t = rig.Run(0.5);
  EXPECT_EQ(t.plan.state, PlanState::kCancelled);
  EXPECT_EQ(t.plan.end_reason, Reason::kEStopLatched);
  ASSERT_TRUE(rig.loop.TrySubmit(SimpleCommand(CommandKind::kEStopClear)));
  t = rig.Run(0.5);
  EXPECT_EQ(t.mode, Mode::kIdle);
  EXPECT_EQ(t.plan.state, PlanState::kCancelled);
  const Pose2d still = t.pose;
  t = rig.Run(0.5);
  EXPECT_EQ(t.pose, still);
}

TEST(PlanTracking, APlanIsRefusedWhileEStopped) {
  Rig rig;
  ASSERT_TRUE(rig.loop.TrySubmit(SimpleCommand(CommandKind::kEStop)));
  rig.Run(0.01);
  const std::uint64_t id = rig.Plan(motion::GotoRequest(1.0, 0.0, 0.0));
  const Telemetry t = rig.Run(0.01);
  EXPECT_EQ(t.plan_received_id, id);
  EXPECT_NE(t.plan.id, id);
  EXPECT_EQ(t.rejected_commands, 1u);
}

TEST(PlanTracking, AFaultMidPlanStopsIt) {
  Rig rig;
  rig.Plan(motion::GotoRequest(2.0, 0.0, 0.0));
  rig.Run(0.3);
  rig.sim.drive->InjectFault(WheelIndex{1}, DriveFault::kDriveError);
  const Telemetry t = rig.Run(0.2);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.plan.state, PlanState::kAborted);
  EXPECT_EQ(t.plan.end_reason, Reason::kDriveFault);
}

TEST(PlanTracking, TheProgressMonitorAbortsOnATrackingError) {
  Rig rig;
  rig.Plan(motion::GotoRequest(2.0, 0.0, 0.0));
  rig.Run(0.3);
  Command reset = SimpleCommand(CommandKind::kOdometryReset);
  reset.pose = Pose2d{0.0, 0.5, 0.0};  // the robot "finds" itself 0.5 m off the path
  ASSERT_TRUE(rig.loop.TrySubmit(reset));
  const Telemetry t = rig.Run(0.05);
  EXPECT_EQ(t.plan.state, PlanState::kAborted);
  EXPECT_EQ(t.plan.end_reason, Reason::kPlanTrackingError);
  EXPECT_EQ(t.reason, Reason::kPlanTrackingError);
  EXPECT_NE(t.mode, Mode::kMoving);
}

TEST(PlanTracking, TheProgressMonitorAbortsWhenTheGoalIsNotReached) {
  Rig rig;
  rig.Plan(motion::GotoRequest(1.0, 0.0, 0.0));
  rig.Run(0.2);
  // The robot keeps "finding" itself 5 mm short of the goal (as if a wheel
  // slipped without the drive noticing): it cannot settle.
  Telemetry t = rig.loop.ReadTelemetry();
  while (t.plan.state == PlanState::kRunning && t.plan.remaining_s > 0.05) t = rig.Run(0.01);
  bool settled_phase_seen = false;
  for (int i = 0; i < 3000 && (t.plan.state == PlanState::kRunning || t.plan.state == PlanState::kSettling); ++i) {
    Command reset = SimpleCommand(CommandKind::kOdometryReset);
    reset.pose = Pose2d{1.0 - 0.005, 0.0, 0.0};
    ASSERT_TRUE(rig.loop.TrySubmit(reset));
    t = rig.Run(0.01);
    settled_phase_seen = settled_phase_seen || t.plan.state == PlanState::kSettling;
  }
  EXPECT_TRUE(settled_phase_seen);
  EXPECT_EQ(t.plan.state, PlanState::kAborted);
  EXPECT_EQ(t.plan.end_reason, Reason::kPlanNoProgress);
}

TEST(PlanTracking, SlotsAreReusedOnlyAfterTheLoopLetsGo) {
  Rig rig;
  TrajectoryPool& pool = rig.loop.trajectories();
  const motion::Plan plan = motion::MakePlan(rig.loop.kinematics(), rig.Limits(), {}, motion::GotoRequest(1.0, 0.0, 0.0));
  // Nothing handled yet: every leased slot stays reserved.
  std::vector<const motion::Trajectory*> seen;
  for (std::size_t i = 0; i < pool.slot_count(); ++i) {
    const SubmitPlanResult r = SubmitPlan(rig.loop, plan, PlanKind::kGoto, 0);
    ASSERT_EQ(r.status, SubmitPlanStatus::kSubmitted);
  }
  EXPECT_EQ(SubmitPlan(rig.loop, plan, PlanKind::kGoto, 0).status, SubmitPlanStatus::kNoSlot);
  rig.Run(0.01);  // the loop handles all three: the last one runs, two are free
  EXPECT_EQ(SubmitPlan(rig.loop, plan, PlanKind::kGoto, 0).status, SubmitPlanStatus::kSubmitted);
  EXPECT_EQ(SubmitPlan(rig.loop, plan, PlanKind::kGoto, 0).status, SubmitPlanStatus::kSubmitted);
  EXPECT_EQ(SubmitPlan(rig.loop, plan, PlanKind::kGoto, 0).status, SubmitPlanStatus::kNoSlot);
}

}  // namespace
}  // namespace mecanumd::testing
