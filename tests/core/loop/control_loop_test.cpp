// Behaviour of the control loop in stepping mode on the simulated drive, with
// the paper preset (config/paper_mecanum.json): r = 0.05 m, wheel speed limit
// 30 rad/s, wheel acceleration 60 rad/s^2, stop 120 rad/s^2, e-stop 400
// rad/s^2, watchdog 0.5 s, 1 kHz.

#include "loop_test_support.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace mecanumd {
namespace {

using testing::MakeLoopOnSim;
using testing::PaperConfig;
using testing::SimpleCommand;
using testing::TwistCommand;

constexpr double kDt = 0.001;

class ControlLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = PaperConfig();
    auto made = MakeLoopOnSim(config_);
    loop_ = std::move(made.loop);
    drive_ = made.drive;
    loop_->Start();
  }

  void Submit(const Command& c) { ASSERT_TRUE(loop_->TrySubmit(c)); }

  Telemetry StepFor(double seconds) {
    const auto n = static_cast<int>(std::lround(seconds / kDt));
    for (int i = 0; i < n; ++i) loop_->Step(kDt);
    return loop_->ReadTelemetry();
  }

  // Keeps re-sending `c` every 100 ms (well within the watchdog) for `seconds`.
  Telemetry HoldFor(const Command& c, double seconds) {
    Telemetry t;
    for (double done = 0.0; done < seconds - 1e-9; done += 0.1) {
      Submit(c);
      t = StepFor(std::min(0.1, seconds - done));
    }
    return t;
  }

  std::vector<LoopEvent> DrainEvents() {
    std::vector<LoopEvent> out;
    while (auto e = loop_->TryPopEvent()) out.push_back(*e);
    return out;
  }

  static bool HasEvent(const std::vector<LoopEvent>& events, LoopEventKind kind) {
    for (const auto& e : events) {
      if (e.kind == kind) return true;
    }
    return false;
  }

  static double MaxAbsCommand(const Telemetry& t) {
    double m = 0.0;
    for (std::size_t i = 0; i < t.wheel_count; ++i) m = std::max(m, std::abs(t.wheels[i].command_rad_s));
    return m;
  }

  RobotConfig config_;
  std::unique_ptr<ControlLoop> loop_;
  SimDrive* drive_{nullptr};
};

TEST_F(ControlLoopTest, ForwardTwistBringsWheelsToInverseKinematicsSpeeds) {
  const Telemetry t = HoldFor(TwistCommand(0.5, 0.0, 0.0), 0.5);
  const WheelVector expected = loop_->kinematics().Inverse(BodyTwist{0.0, 0.5, 0.0});
  ASSERT_EQ(t.wheel_count, 4);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(expected[static_cast<Eigen::Index>(i)], 10.0, 1e-12);  // v / r
    EXPECT_NEAR(t.wheels[i].command_rad_s, 10.0, 1e-12);
    EXPECT_NEAR(t.wheels[i].measured_rad_s, 10.0, 1e-3) << "wheel " << i;
  }
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_EQ(t.command_kind, ActiveCommand::kTwist);
  EXPECT_NEAR(t.measured_twist.vx_m_s, 0.5, 1e-4);
  EXPECT_NEAR(t.measured_twist.vy_m_s, 0.0, 1e-9);
  EXPECT_NEAR(t.measured_twist.wz_rad_s, 0.0, 1e-9);
}

TEST_F(ControlLoopTest, OneMetreForwardAtHalfMetrePerSecondEndsNearOneZeroZero) {
  // Re-send while short of the mark minus the stopping distance
  // (v^2 / 2a with a = 120 rad/s^2 * 0.05 m = 6 m/s^2), then stop.
  const double stop_distance_m = 0.5 * 0.5 / (2.0 * 6.0);
  Telemetry t = loop_->ReadTelemetry();
  int guard = 0;
  while (t.pose.x_m < 1.0 - stop_distance_m && guard++ < 10000) {
    if (guard % 100 == 1) Submit(TwistCommand(0.5, 0.0, 0.0));
    loop_->Step(kDt);
    t = loop_->ReadTelemetry();
  }
  Submit(SimpleCommand(CommandKind::kStop));
  t = StepFor(0.5);
  EXPECT_EQ(t.mode, Mode::kIdle);
  EXPECT_EQ(t.reason, Reason::kStopRequested);
  EXPECT_NEAR(t.pose.x_m, 1.0, 0.015);
  EXPECT_NEAR(t.pose.y_m, 0.0, 1e-9);
  EXPECT_NEAR(t.pose.theta_rad, 0.0, 1e-9);
}

TEST_F(ControlLoopTest, WorldFrameCommandAfterQuarterTurnMovesAlongWorldX) {
  // Turn on the spot to about +90 degrees.
  Telemetry t = loop_->ReadTelemetry();
  int guard = 0;
  while (t.pose.theta_rad < std::numbers::pi / 2 - 0.03 && guard++ < 10000) {
    if (guard % 100 == 1) Submit(TwistCommand(0.0, 0.0, 1.0));
    loop_->Step(kDt);
    t = loop_->ReadTelemetry();
  }
  Submit(SimpleCommand(CommandKind::kStop));
  t = StepFor(0.3);
  ASSERT_NEAR(t.pose.theta_rad, std::numbers::pi / 2, 0.05);
  const Pose2d before = t.pose;

  t = HoldFor(TwistCommand(0.4, 0.0, 0.0, Frame::kWorld), 1.0);
  EXPECT_EQ(t.command_frame, Frame::kWorld);
  // Facing world +y, world +x is the body's right: vy < 0 in B.
  EXPECT_NEAR(t.measured_twist.vx_m_s, 0.4 * std::cos(-t.pose.theta_rad), 1e-3);
  EXPECT_NEAR(t.measured_twist.vy_m_s, 0.4 * std::sin(-t.pose.theta_rad), 1e-3);
  const double dx = t.pose.x_m - before.x_m;
  const double dy = t.pose.y_m - before.y_m;
  EXPECT_GT(dx, 0.3);
  EXPECT_LT(std::abs(dy), 1e-6);
  EXPECT_NEAR(t.pose.theta_rad, before.theta_rad, 1e-6);  // the turn's lag has decayed to ~1e-7
}

TEST_F(ControlLoopTest, TooFastTwistIsScaledKeepingDirectionAndRampsAlongAStraightLine) {
  // Make the acceleration limits differ so one wheel governs the ramp.
  Command limits = SimpleCommand(CommandKind::kSetLimits);
  limits.limits = LiveLimitsFromConfig(config_);
  limits.limits.max_accel_rad_s2[2] = 20.0;
  Submit(limits);

  const BodyTwist requested{1.0, 2.0, 1.0};  // wz, vx, vy: far beyond 30 rad/s
  const Eigen::Vector3d dir = requested.AsVector().normalized();
  Telemetry previous = loop_->ReadTelemetry();
  double scale = 0.0;
  for (int cycle = 0; cycle < 3000; ++cycle) {
    if (cycle % 100 == 0) Submit(TwistCommand(requested.vx_m_s, requested.vy_m_s, requested.wz_rad_s));
    loop_->Step(kDt);
    const Telemetry t = loop_->ReadTelemetry();
    for (std::size_t i = 0; i < 4; ++i) {
      const double accel = std::abs(t.wheels[i].command_rad_s - previous.wheels[i].command_rad_s) / kDt;
      const double limit = i == 2 ? 20.0 : 60.0;
      ASSERT_LE(accel, limit * (1 + 1e-9)) << "cycle " << cycle << " wheel " << i;
      ASSERT_LE(std::abs(t.wheels[i].command_rad_s), 30.0 + 1e-9);
    }
    // The applied twist stays parallel to the request during the whole ramp.
    const Eigen::Vector3d applied = t.twist.AsVector();
    ASSERT_LT(applied.cross(dir).norm(), 1e-9 * std::max(1.0, applied.norm())) << "cycle " << cycle;
    ASSERT_GE(applied.dot(dir), 0.0);
    scale = t.saturation_scale;
    previous = t;
  }
  const Telemetry t = loop_->ReadTelemetry();
  EXPECT_LT(scale, 1.0);
  EXPECT_GE(t.limiting_wheel, 0);
  // At the end: exactly the scaled twist, with the limiting wheel at 30 rad/s.
  EXPECT_NEAR(t.twist.wz_rad_s, requested.wz_rad_s * scale, 1e-9);
  EXPECT_NEAR(t.twist.vx_m_s, requested.vx_m_s * scale, 1e-9);
  EXPECT_NEAR(t.twist.vy_m_s, requested.vy_m_s * scale, 1e-9);
  EXPECT_NEAR(std::abs(t.wheels[static_cast<std::size_t>(t.limiting_wheel)].command_rad_s), 30.0, 1e-9);
}

TEST_F(ControlLoopTest, StopRampsDownAtStopDecelerationAlongTheSameLine) {
  HoldFor(TwistCommand(0.5, 0.3, 0.5), 1.0);
  Submit(SimpleCommand(CommandKind::kStop));
  Telemetry previous = loop_->ReadTelemetry();
  const Eigen::Vector3d dir = previous.twist.AsVector().normalized();
  bool saw_stopping = false;
  for (int cycle = 0; cycle < 500; ++cycle) {
    loop_->Step(kDt);
    const Telemetry t = loop_->ReadTelemetry();
    for (std::size_t i = 0; i < 4; ++i) {
      ASSERT_LE(std::abs(t.wheels[i].command_rad_s - previous.wheels[i].command_rad_s) / kDt, 120.0 * (1 + 1e-9));
    }
    ASSERT_LT(t.twist.AsVector().cross(dir).norm(), 1e-9);
    if (t.mode == Mode::kStopping) {
      saw_stopping = true;
      EXPECT_EQ(t.reason, Reason::kStopRequested);
    }
    previous = t;
  }
  EXPECT_TRUE(saw_stopping);
  EXPECT_EQ(previous.mode, Mode::kIdle);
  EXPECT_EQ(previous.command_kind, ActiveCommand::kNone);
  EXPECT_EQ(MaxAbsCommand(previous), 0.0);
}

TEST_F(ControlLoopTest, WheelSpeedCommandIsScaledUniformly) {
  Command c = SimpleCommand(CommandKind::kWheels);
  c.wheel_count = 4;
  c.wheel_speed_rad_s = {60.0, 30.0, 0.0, -15.0};
  const Telemetry t = HoldFor(c, 1.0);  // 30 rad/s at 60 rad/s^2 takes 0.5 s
  EXPECT_EQ(t.command_kind, ActiveCommand::kWheels);
  EXPECT_NEAR(t.saturation_scale, 0.5, 1e-12);
  EXPECT_EQ(t.limiting_wheel, 0);
  EXPECT_NEAR(t.wheels[0].command_rad_s, 30.0, 1e-9);
  EXPECT_NEAR(t.wheels[1].command_rad_s, 15.0, 1e-9);
  EXPECT_NEAR(t.wheels[2].command_rad_s, 0.0, 1e-9);
  EXPECT_NEAR(t.wheels[3].command_rad_s, -7.5, 1e-9);
}

TEST_F(ControlLoopTest, WheelSpeedCommandWithWrongCountIsRejected) {
  Command c = SimpleCommand(CommandKind::kWheels);
  c.wheel_count = 3;
  Submit(c);
  const Telemetry t = StepFor(0.01);
  EXPECT_EQ(t.rejected_commands, 1U);
  EXPECT_EQ(t.command_kind, ActiveCommand::kNone);
}

TEST_F(ControlLoopTest, WatchdogStopsAfterSilenceAndNextCommandWorksAtOnce) {
  Submit(TwistCommand(0.5, 0.0, 0.0));
  Telemetry t = StepFor(0.499);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_NEAR(t.command_age_s, 0.498, 1e-9);
  t = StepFor(0.002);
  EXPECT_EQ(t.mode, Mode::kStopping);
  EXPECT_EQ(t.reason, Reason::kWatchdogExpired);
  EXPECT_EQ(t.command_kind, ActiveCommand::kNone);
  EXPECT_TRUE(HasEvent(DrainEvents(), LoopEventKind::kWatchdogFired));
  t = StepFor(0.5);
  EXPECT_EQ(t.mode, Mode::kIdle);
  EXPECT_EQ(t.reason, Reason::kWatchdogExpired);
  EXPECT_EQ(MaxAbsCommand(t), 0.0);

  Submit(TwistCommand(0.5, 0.0, 0.0));
  t = StepFor(kDt);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_EQ(t.reason, Reason::kNone);
  EXPECT_NEAR(t.wheels[0].command_rad_s, 60.0 * kDt, 1e-12);  // first ramp step
}

TEST_F(ControlLoopTest, ReSendingWithinWatchdogKeepsMoving) {
  const Telemetry t = HoldFor(TwistCommand(0.2, 0.0, 0.0), 3.0);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_FALSE(HasEvent(DrainEvents(), LoopEventKind::kWatchdogFired));
}

TEST_F(ControlLoopTest, EStopLatchesRefusesMotionAndStaysStillAfterClearUntilNewCommand) {
  HoldFor(TwistCommand(0.5, 0.0, 0.0), 0.5);
  Submit(SimpleCommand(CommandKind::kEStop));
  Telemetry previous = loop_->ReadTelemetry();
  int cycles_to_zero = 0;
  for (int cycle = 0; cycle < 100; ++cycle) {
    loop_->Step(kDt);
    const Telemetry t = loop_->ReadTelemetry();
    EXPECT_EQ(t.mode, Mode::kEStop);
    EXPECT_EQ(t.reason, Reason::kEStopLatched);
    EXPECT_TRUE(t.estop);
    for (std::size_t i = 0; i < 4; ++i) {
      ASSERT_LE(std::abs(t.wheels[i].command_rad_s - previous.wheels[i].command_rad_s) / kDt, 400.0 * (1 + 1e-9));
    }
    if (MaxAbsCommand(t) > 0.0) cycles_to_zero = cycle + 1;
    previous = t;
  }
  EXPECT_EQ(cycles_to_zero, 24);  // 10 rad/s at 0.4 rad/s per cycle: 25 cycles
  EXPECT_TRUE(HasEvent(DrainEvents(), LoopEventKind::kEStopLatched));

  // Motion is refused and counted; stop is harmless.
  Submit(TwistCommand(0.5, 0.0, 0.0));
  Submit(SimpleCommand(CommandKind::kStop));
  Telemetry t = StepFor(0.1);
  EXPECT_EQ(t.mode, Mode::kEStop);
  EXPECT_EQ(t.rejected_commands, 1U);
  EXPECT_EQ(MaxAbsCommand(t), 0.0);
  EXPECT_TRUE(HasEvent(DrainEvents(), LoopEventKind::kCommandRejected));

  // The latch holds without an explicit clear, however long.
  t = StepFor(2.0);
  EXPECT_EQ(t.mode, Mode::kEStop);

  Submit(SimpleCommand(CommandKind::kEStopClear));
  t = StepFor(1.0);
  EXPECT_EQ(t.mode, Mode::kIdle);
  EXPECT_EQ(t.reason, Reason::kEStopCleared);
  EXPECT_FALSE(t.estop);
  EXPECT_EQ(MaxAbsCommand(t), 0.0);
  EXPECT_TRUE(HasEvent(DrainEvents(), LoopEventKind::kEStopCleared));

  Submit(TwistCommand(0.5, 0.0, 0.0));
  t = StepFor(0.5);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_NEAR(t.wheels[0].command_rad_s, 10.0, 1e-9);
}

TEST_F(ControlLoopTest, EStopActsBeforeEveryQueuedCommand) {
  // twist (queued), e-stop (the latch, not the queue), twist (queued): the
  // latch is applied first, so both queued twists are refused.
  Submit(TwistCommand(0.1, 0.0, 0.0));
  loop_->RequestEStop();
  EXPECT_TRUE(loop_->estop_latched());
  Submit(TwistCommand(0.3, 0.0, 0.0));
  Telemetry t = StepFor(kDt);
  EXPECT_EQ(t.rejected_commands, 2U);
  EXPECT_EQ(t.mode, Mode::kEStop);
  loop_->RequestEStopClear();
  EXPECT_FALSE(loop_->estop_latched());
  Submit(TwistCommand(0.3, 0.0, 0.0));
  t = StepFor(kDt);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_NEAR(t.command_twist[1], 0.3, 1e-12);
}

TEST_F(ControlLoopTest, EStopTakesEffectInTheNextCycleHoweverFullTheQueueIs) {
  HoldFor(TwistCommand(0.5, 0.0, 0.0), 0.3);
  std::size_t queued = 0;
  while (loop_->TrySubmit(TwistCommand(0.5, 0.0, 0.0))) ++queued;
  EXPECT_EQ(queued, kCommandQueueCapacity);
  Command estop;
  estop.kind = CommandKind::kEStop;
  EXPECT_TRUE(loop_->TrySubmit(estop));  // never queued, never refused
  const Telemetry t = StepFor(kDt);
  EXPECT_EQ(t.mode, Mode::kEStop);
  EXPECT_TRUE(t.estop);
  EXPECT_EQ(t.rejected_commands, kCommandQueueCapacity);
}

TEST_F(ControlLoopTest, AnEStopClearedBeforeTheLoopSawItStillCancelsMotion) {
  HoldFor(TwistCommand(0.5, 0.0, 0.0), 0.3);
  loop_->RequestEStop();
  loop_->RequestEStopClear();
  const Telemetry t = StepFor(kDt);
  EXPECT_NE(t.mode, Mode::kMoving);
  EXPECT_EQ(t.reason, Reason::kEStopCleared);
  EXPECT_FALSE(t.estop);
  const auto events = DrainEvents();
  EXPECT_TRUE(HasEvent(events, LoopEventKind::kEStopLatched));
  EXPECT_TRUE(HasEvent(events, LoopEventKind::kEStopCleared));
}

TEST_F(ControlLoopTest, InjectedDriveErrorZeroesEveryWheelInTheSameCycleAndIsReported) {
  HoldFor(TwistCommand(0.5, 0.0, 0.2), 0.5);
  drive_->InjectFault(WheelIndex{2}, DriveFault::kDriveError);
  Telemetry t = StepFor(kDt);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.reason, Reason::kDriveFault);
  EXPECT_EQ(t.fault_wheel, 2);
  EXPECT_EQ(t.fault, DriveFault::kDriveError);
  EXPECT_EQ(t.wheels[2].fault, DriveFault::kDriveError);
  EXPECT_FALSE(t.backend_ok);
  EXPECT_EQ(MaxAbsCommand(t), 0.0);
  const auto events = DrainEvents();
  ASSERT_TRUE(HasEvent(events, LoopEventKind::kDriveFault));
  for (const auto& e : events) {
    if (e.kind == LoopEventKind::kDriveFault) {
      EXPECT_EQ(e.wheel, 2);
      EXPECT_EQ(e.fault, DriveFault::kDriveError);
    }
  }

  // Motion is refused until a fault clear succeeds.
  Submit(TwistCommand(0.5, 0.0, 0.0));
  t = StepFor(0.2);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.rejected_commands, 1U);
  EXPECT_EQ(MaxAbsCommand(t), 0.0);

  Submit(SimpleCommand(CommandKind::kFaultClear));
  t = StepFor(0.1);
  EXPECT_EQ(t.mode, Mode::kIdle);
  EXPECT_EQ(t.fault_wheel, -1);
  EXPECT_EQ(t.wheels[2].fault, DriveFault::kNone);
  EXPECT_TRUE(t.backend_ok);
  EXPECT_TRUE(HasEvent(DrainEvents(), LoopEventKind::kFaultCleared));

  t = HoldFor(TwistCommand(0.5, 0.0, 0.0), 0.5);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_NEAR(t.wheels[0].command_rad_s, 10.0, 1e-9);
}

TEST_F(ControlLoopTest, PersistentStallIsDetectedAndSurvivesFaultClear) {
  Submit(TwistCommand(0.5, 0.0, 0.0));
  drive_->InjectFault(WheelIndex{1}, DriveFault::kStalled, /*persistent=*/true);
  Telemetry t = StepFor(0.05);
  EXPECT_EQ(t.mode, Mode::kMoving);  // not yet detected (detection time 0.1 s)
  EXPECT_EQ(t.wheels[1].measured_rad_s, 0.0);
  t = StepFor(0.2);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.fault_wheel, 1);
  EXPECT_EQ(t.fault, DriveFault::kStalled);
  EXPECT_EQ(MaxAbsCommand(t), 0.0);

  Submit(SimpleCommand(CommandKind::kFaultClear));
  t = StepFor(0.1);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.fault, DriveFault::kStalled);
  EXPECT_FALSE(HasEvent(DrainEvents(), LoopEventKind::kFaultCleared));
}

TEST_F(ControlLoopTest, FrozenEncoderIsReportedAfterDetectionTime) {
  Submit(TwistCommand(0.0, 0.5, 0.0));
  drive_->InjectFault(WheelIndex{3}, DriveFault::kEncoderFrozen);
  const Telemetry t = StepFor(0.3);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.fault_wheel, 3);
  EXPECT_EQ(t.fault, DriveFault::kEncoderFrozen);
  Submit(SimpleCommand(CommandKind::kFaultClear));
  EXPECT_EQ(StepFor(0.01).mode, Mode::kIdle);
}

TEST_F(ControlLoopTest, CommanderLostStopsOnlyItsOwnMotion) {
  Submit(TwistCommand(0.5, 0.0, 0.0, Frame::kBody, 7));
  StepFor(0.2);
  Submit(SimpleCommand(CommandKind::kCommanderLost, 8));  // someone else
  Submit(SimpleCommand(CommandKind::kCommanderLost, 0));  // anonymous: never matches
  Telemetry t = StepFor(kDt);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_EQ(t.commander, 7U);
  Submit(SimpleCommand(CommandKind::kCommanderLost, 7));
  t = StepFor(kDt);
  EXPECT_EQ(t.mode, Mode::kStopping);
  EXPECT_EQ(t.reason, Reason::kCommanderDisconnected);
  EXPECT_EQ(t.command_kind, ActiveCommand::kNone);
  EXPECT_TRUE(HasEvent(DrainEvents(), LoopEventKind::kCommanderLost));
}

TEST_F(ControlLoopTest, SetLimitsAppliesNewSpeedLimitAtTheNextCycle) {
  Command limits = SimpleCommand(CommandKind::kSetLimits);
  limits.limits = LiveLimitsFromConfig(config_);
  for (std::size_t i = 0; i < 4; ++i) limits.limits.max_wheel_speed_rad_s[i] = 5.0;
  Submit(limits);
  const Telemetry t = HoldFor(TwistCommand(0.5, 0.0, 0.0), 0.5);
  EXPECT_NEAR(t.saturation_scale, 0.5, 1e-12);
  EXPECT_NEAR(t.wheels[0].command_rad_s, 5.0, 1e-12);
  EXPECT_EQ(t.wheels[0].limit_rad_s, 5.0);
}

TEST_F(ControlLoopTest, SetLimitsWithWrongWheelCountIsRejected) {
  Command limits = SimpleCommand(CommandKind::kSetLimits);
  limits.limits = LiveLimitsFromConfig(config_);
  limits.limits.wheel_count = 3;
  Submit(limits);
  const Telemetry t = StepFor(kDt);
  EXPECT_EQ(t.rejected_commands, 1U);
  EXPECT_EQ(t.wheels[0].limit_rad_s, 30.0);
}

TEST_F(ControlLoopTest, OdometryResetSetsThePose) {
  Command reset = SimpleCommand(CommandKind::kOdometryReset);
  reset.pose = Pose2d{1.5, -2.0, 0.25};
  Submit(reset);
  const Telemetry t = StepFor(kDt);
  EXPECT_EQ(t.pose, (Pose2d{1.5, -2.0, 0.25}));
}

TEST_F(ControlLoopTest, FullQueueRefusesSubmission) {
  for (std::size_t i = 0; i < kCommandQueueCapacity; ++i) EXPECT_TRUE(loop_->TrySubmit(TwistCommand(0.1, 0, 0)));
  EXPECT_FALSE(loop_->TrySubmit(TwistCommand(0.1, 0, 0)));
  loop_->Step(kDt);
  EXPECT_TRUE(loop_->TrySubmit(TwistCommand(0.1, 0, 0)));
}

TEST_F(ControlLoopTest, SeqAndTimeAdvanceOncePerStep) {
  const Telemetry t0 = loop_->ReadTelemetry();
  EXPECT_EQ(t0.seq, 0U);
  const Telemetry t = StepFor(0.25);
  EXPECT_EQ(t.seq, 250U);
  EXPECT_EQ(t.loop.cycles, 250U);
  EXPECT_NEAR(t.time_s, 0.25, 1e-9);
  EXPECT_EQ(t.loop.rate_hz, 1000.0);
  EXPECT_EQ(t.loop.overruns, 0U);
  EXPECT_EQ(t.loop.latency_histogram[0], 250U);  // stepping mode: zero latency
}

TEST_F(ControlLoopTest, ShutdownRampsToZeroAtEStopDecelerationAndStopsTheDrive) {
  HoldFor(TwistCommand(0.5, 0.0, 0.0), 0.5);
  EXPECT_TRUE(loop_->Shutdown());
  const Telemetry t = loop_->ReadTelemetry();
  EXPECT_EQ(t.reason, Reason::kShutdown);
  EXPECT_EQ(MaxAbsCommand(t), 0.0);
  // 10 rad/s at 400 rad/s^2 takes 25 ms; then zero is held until the
  // simulated wheels, which lag their command, are measured at rest.
  EXPECT_GE(t.time_s, 0.5 + 0.025 - 1e-9);
  EXPECT_LT(t.time_s, 0.5 + 2.0);
  for (std::size_t i = 0; i < t.wheel_count; ++i) {
    EXPECT_LE(std::abs(t.wheels[i].measured_rad_s), 0.01 * t.wheels[i].limit_rad_s) << "wheel " << i;
  }
  EXPECT_FALSE(loop_->running());
  EXPECT_FALSE(drive_->active());
  EXPECT_THROW(loop_->Step(kDt), std::logic_error);
}

TEST(ControlLoopStepping, SameCommandsGiveBitIdenticalTelemetry) {
  RobotConfig config = PaperConfig();
  config.drive.sim.noise_rad_s = 0.05;
  config.drive.sim.encoder_counts_per_rev = 4096;
  auto run = [&config] {
    auto made = MakeLoopOnSim(config);
    made.loop->Start();
    for (int i = 0; i < 2000; ++i) {
      if (i % 100 == 0) {
        EXPECT_TRUE(made.loop->TrySubmit(TwistCommand(0.3, 0.2, 0.4)));
      }
      made.loop->Step(kDt);
    }
    return made.loop->ReadTelemetry();
  };
  const Telemetry a = run();
  const Telemetry b = run();
  EXPECT_EQ(a.pose, b.pose);
  EXPECT_EQ(a.measured_twist, b.measured_twist);
  EXPECT_GT(a.pose.x_m, 0.1);
}

}  // namespace
}  // namespace mecanumd

namespace mecanumd {
namespace {

class FeedbackCheckTest : public ::testing::TestWithParam<SimFeedbackCorruption> {};

TEST_P(FeedbackCheckTest, InvalidFeedbackIsAFaultForThatWheelAndNeverReachesOdometry) {
  const RobotConfig config = testing::PaperConfig();
  auto made = testing::MakeLoopOnSim(config);
  made.loop->Start();
  for (int i = 0; i < 300; ++i) {
    if (i % 100 == 0) {
      ASSERT_TRUE(made.loop->TrySubmit(testing::TwistCommand(0.5, 0.0, 0.2)));
    }
    made.loop->Step(kDt);
  }
  const Telemetry moving = made.loop->ReadTelemetry();
  ASSERT_EQ(moving.mode, Mode::kMoving);

  made.drive->InjectFeedbackCorruption(WheelIndex{1}, GetParam());
  made.loop->Step(kDt);
  const Telemetry t = made.loop->ReadTelemetry();
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.fault_wheel, 1);
  EXPECT_EQ(t.fault, DriveFault::kInvalidFeedback);
  EXPECT_EQ(t.wheels[1].fault, DriveFault::kInvalidFeedback);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(t.wheels[i].command_rad_s, 0.0) << "wheel " << i;  // in this very cycle
  EXPECT_TRUE(std::isfinite(t.pose.x_m) && std::isfinite(t.pose.y_m) && std::isfinite(t.pose.theta_rad));
  EXPECT_TRUE(std::isfinite(t.measured_twist.vx_m_s) && std::isfinite(t.measured_twist.wz_rad_s));
  EXPECT_TRUE(std::isfinite(t.wheels[1].measured_rad_s) && std::isfinite(t.wheels[1].position_rad));

  // It stays a fault while the drive keeps reporting it, and clears when it stops.
  for (int i = 0; i < 50; ++i) made.loop->Step(kDt);
  EXPECT_EQ(made.loop->ReadTelemetry().mode, Mode::kFault);
  EXPECT_TRUE(std::isfinite(made.loop->ReadTelemetry().pose.x_m));
  Command clear;
  clear.kind = CommandKind::kFaultClear;
  ASSERT_TRUE(made.loop->TrySubmit(clear));
  made.loop->Step(kDt);
  made.loop->Step(kDt);
  EXPECT_EQ(made.loop->ReadTelemetry().mode, Mode::kIdle);
}

INSTANTIATE_TEST_SUITE_P(Corruptions, FeedbackCheckTest,
                         ::testing::Values(SimFeedbackCorruption::kNanSpeed, SimFeedbackCorruption::kImpossibleSpeed,
                                           SimFeedbackCorruption::kNanPosition));

// A drive that is not active (not ready) gets zero, and the ramp starts from
// zero again when it is back instead of jumping to the old command.
class NotReadyDrive final : public Drive {
 public:
  explicit NotReadyDrive(std::size_t wheels) : wheels_(wheels) {}
  [[nodiscard]] std::string_view kind() const override { return "test"; }
  void Configure() override {}
  void Activate() override {}
  void BeginActivate() override {}
  [[nodiscard]] DriveLifecycle lifecycle() const override { return ready_ ? DriveLifecycle::kActive : DriveLifecycle::kActivating; }
  DriveStatus Write(const WheelVector& command_rad_s, double, double) override {
    last_command_ = command_rad_s;
    return ready_ ? DriveStatus::kOk : DriveStatus::kInactive;
  }
  DriveStatus Read(DriveFeedback& feedback, double, double) override {
    feedback.wheel_count = static_cast<std::uint8_t>(wheels_);
    return ready_ ? DriveStatus::kOk : DriveStatus::kInactive;
  }
  bool ClearFaults() override { return true; }
  bool Deactivate(std::chrono::milliseconds) override { return true; }
  bool ready_{true};
  WheelVector last_command_;
  std::size_t wheels_;
};

TEST(DriveNotReady, HoldsTheRampAtZero) {
  const RobotConfig config = testing::PaperConfig();
  auto drive = std::make_unique<NotReadyDrive>(4);
  NotReadyDrive* d = drive.get();
  ControlLoop loop(config, std::move(drive));
  loop.Start();
  const auto hold = [&](int cycles) {
    for (int i = 0; i < cycles; ++i) {
      if (i % 100 == 0) {
        ASSERT_TRUE(loop.TrySubmit(testing::TwistCommand(0.5, 0.0, 0.0)));
      }
      loop.Step(kDt);
    }
  };
  hold(400);
  ASSERT_NEAR(loop.ReadTelemetry().wheels[0].command_rad_s, 10.0, 1e-9);
  d->ready_ = false;
  hold(100);
  EXPECT_EQ(loop.ReadTelemetry().wheels[0].command_rad_s, 0.0);
  EXPECT_FALSE(loop.ReadTelemetry().backend_ok);
  d->ready_ = true;
  hold(1);
  // One cycle's worth of the 60 rad/s^2 ramp, not a step to 10 rad/s.
  EXPECT_NEAR(d->last_command_[0], 60.0 * kDt, 1e-9);
}

}  // namespace
}  // namespace mecanumd
