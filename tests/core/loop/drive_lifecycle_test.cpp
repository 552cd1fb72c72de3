// The drive lifecycle through the seam, on the simulated drive: the loop
// configures and activates it (before it runs, or polling a slow enable each
// cycle), the state shows the lifecycle, an activation that times out is a
// fault with the wheel and the reason, and its reset runs the enable again.

#include "core/drive/sim_drive.hpp"
#include "core/loop/control_loop.hpp"
#include "loop_test_support.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <memory>

namespace mecanumd {
namespace {

using testing::PaperConfig;
using testing::SimpleCommand;
using testing::TwistCommand;

constexpr double kDt = 0.001;

struct Rig {
  explicit Rig(double enable_delay_s, double activate_timeout_s = 5.0) {
    config = PaperConfig();
    config.drive.sim.enable_delay_s = enable_delay_s;
    config.drive.sim.activate_timeout_s = activate_timeout_s;
    auto d = std::make_unique<SimDrive>(config.drive.sim, config.wheels.size());
    drive = d.get();
    loop = std::make_unique<ControlLoop>(config, std::move(d));
  }
  void Run(double seconds, bool twist = true) {
    const int n = static_cast<int>(seconds / kDt + 0.5);
    for (int i = 0; i < n; ++i) {
      if (twist && i % 50 == 0) {
        ASSERT_TRUE(loop->TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
      }
      loop->Step(kDt);
    }
  }
  RobotConfig config;
  SimDrive* drive{nullptr};
  std::unique_ptr<ControlLoop> loop;
};

TEST(DriveLifecycle, StartConfiguresAndActivatesBeforeTheLoopRuns) {
  Rig rig(0.0);
  EXPECT_EQ(rig.drive->lifecycle(), DriveLifecycle::kUnconfigured);
  rig.loop->Start();
  EXPECT_EQ(rig.drive->lifecycle(), DriveLifecycle::kActive);
  EXPECT_EQ(rig.loop->ReadTelemetry().drive_state, DriveLifecycle::kActive);
  EXPECT_FALSE(rig.loop->ReadTelemetry().bus.present);  // no bus on the simulator
  rig.Run(0.2);
  EXPECT_GT(rig.loop->ReadTelemetry().wheels[0].command_rad_s, 0.0);
  EXPECT_TRUE(rig.loop->Shutdown());
  EXPECT_EQ(rig.drive->lifecycle(), DriveLifecycle::kInactive);
}

TEST(DriveLifecycle, ASlowEnableIsPolledEachCycleAndHoldsTheWheelsAtZero) {
  Rig rig(0.25);
  rig.loop->Start(ControlLoop::Activation::kInLoop);  // returns at once
  EXPECT_EQ(rig.loop->ReadTelemetry().drive_state, DriveLifecycle::kActivating);
  rig.Run(0.2);
  const Telemetry during = rig.loop->ReadTelemetry();
  EXPECT_EQ(during.drive_state, DriveLifecycle::kActivating);
  EXPECT_NE(during.mode, Mode::kFault);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(during.wheels[i].command_rad_s, 0.0) << i;
  rig.Run(0.1);
  const Telemetry after = rig.loop->ReadTelemetry();
  EXPECT_EQ(after.drive_state, DriveLifecycle::kActive);
  EXPECT_TRUE(after.backend_ok);
  // Ramping from zero (60 rad/s^2 in the paper preset), not a step.
  EXPECT_GT(after.wheels[0].command_rad_s, 0.0);
  EXPECT_LT(after.wheels[0].command_rad_s, 60.0 * 0.06);
}

TEST(DriveLifecycle, AnActivationBeyondItsTimeoutIsAFaultAndTheResetEnablesAgain) {
  // Before the loop: refused at once with the figures.
  {
    Rig rig(2.0, 0.1);
    try {
      rig.loop->Start();
      FAIL() << "Start() should throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::strstr(e.what(), "activate_timeout_s"), nullptr) << e.what();
    }
  }
  // In the loop: a fault naming every wheel, "enable_timeout".
  Rig rig(2.0, 0.1);
  rig.loop->Start(ControlLoop::Activation::kInLoop);
  rig.Run(0.15, false);
  Telemetry t = rig.loop->ReadTelemetry();
  EXPECT_EQ(t.drive_state, DriveLifecycle::kError);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.fault_wheel, 0);
  ASSERT_NE(t.wheels[3].fault_detail, nullptr);
  EXPECT_STREQ(t.wheels[3].fault_detail, "enable_timeout");
  // The reset re-runs the activation: resetting, then (still too slow) error again.
  ASSERT_TRUE(rig.loop->TrySubmit(SimpleCommand(CommandKind::kFaultClear)));
  rig.Run(0.01, false);
  t = rig.loop->ReadTelemetry();
  EXPECT_EQ(t.drive_state, DriveLifecycle::kResetting);
  EXPECT_TRUE(t.fault_reset_pending);
  EXPECT_EQ(t.mode, Mode::kFault);
  rig.Run(0.15, false);
  t = rig.loop->ReadTelemetry();
  EXPECT_EQ(t.drive_state, DriveLifecycle::kError);
  EXPECT_FALSE(t.fault_reset_pending);
  EXPECT_EQ(t.mode, Mode::kFault);
}

TEST(DriveLifecycle, AFaultIsTheErrorStateUntilItsReset) {
  Rig rig(0.0);
  rig.loop->Start();
  rig.Run(0.1);
  rig.drive->InjectFault(WheelIndex{2}, DriveFault::kDriveError);
  rig.Run(0.01);
  EXPECT_EQ(rig.loop->ReadTelemetry().drive_state, DriveLifecycle::kError);
  ASSERT_TRUE(rig.loop->TrySubmit(SimpleCommand(CommandKind::kFaultClear)));
  rig.Run(0.01, false);
  EXPECT_EQ(rig.loop->ReadTelemetry().drive_state, DriveLifecycle::kActive);
  EXPECT_NE(rig.loop->ReadTelemetry().mode, Mode::kFault);
}

}  // namespace
}  // namespace mecanumd
