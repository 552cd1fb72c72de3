// The control loop on the SocketCAN backend against simulated nodes: a twist
// becomes velocity frames; feedback reaches the state and the odometry
// (from position deltas); every fault stops all wheels within two CAN cycles
// with the wheel and the reason; the fault reset completes asynchronously,
// only after the next heartbeat; the drive-side watchdog stops the nodes
// when the controller goes silent or dies.

#include "can_test_support.hpp"
#include "loop_test_support.hpp"

#include <gtest/gtest.h>

#include <linux/can/error.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <thread>

namespace mecanumd {
namespace {

using can::NodeFault;
using can::NodePhase;
using testing::CanConfig;
using testing::CanRig;
using testing::SimpleCommand;
using testing::TwistCommand;
namespace odrive = can::odrive;
namespace cia402 = can::cia402;

using testing::CommandIn;

TEST(SocketCanLoop, TwistBecomesTheInverseKinematicsInVelocityFrames) {
  for (CanProtocol p : {CanProtocol::kOdrive, CanProtocol::kCia402}) {
    CanRig rig(CanConfig(p));
    ControlLoop& loop = rig.MakeLoop();
    const BodyTwist twist{0.2, 0.3, -0.1};
    for (int i = 0; i < 150; ++i) {  // past the acceleration ramp
      ASSERT_TRUE(loop.TrySubmit(TwistCommand(twist.vx_m_s, twist.vy_m_s, twist.wz_rad_s)));
      rig.Step();
    }
    const WheelVector u = loop.kinematics().Inverse(twist);
    rig.bus->ClearLog();
    rig.Step();
    int seen = 0;
    for (const auto& l : rig.Received()) {
      const double v = CommandIn(l.frame, p);
      if (std::isnan(v)) continue;
      const std::uint32_t node = p == CanProtocol::kOdrive ? odrive::NodeOf(can::StandardId(l.frame)) : (l.frame.can_id & 0x7F);
      const std::size_t w = node - 1;
      const auto& cw = rig.config.drive.socketcan.wheels[w];
      const double turns = u[static_cast<Eigen::Index>(w)] * cw.gear_ratio * cw.direction / (2 * std::numbers::pi);
      if (p == CanProtocol::kOdrive) {
        EXPECT_EQ(v, static_cast<float>(turns)) << "wheel " << w;
      } else {
        EXPECT_EQ(v, std::lround(turns * 1000.0)) << "wheel " << w;
      }
      ++seen;
    }
    EXPECT_EQ(seen, 4);
    // Feedback reaches the state, and the odometry integrates the positions.
    const Telemetry t = loop.ReadTelemetry();
    EXPECT_EQ(t.odometry_source, OdometrySource::kWheelPositions);
    EXPECT_EQ(t.mode, Mode::kMoving);
    for (int w = 0; w < 4; ++w) EXPECT_NEAR(t.wheels[w].measured_rad_s, u[w], 0.05) << w;
    EXPECT_NEAR(t.measured_twist.vx_m_s, twist.vx_m_s, 0.01);
    EXPECT_NEAR(t.measured_twist.vy_m_s, twist.vy_m_s, 0.01);
    EXPECT_NEAR(t.measured_twist.wz_rad_s, twist.wz_rad_s, 0.01);
    EXPECT_GT(t.pose.x_m, 0.05);
    EXPECT_TRUE(t.backend_ok);
  }
}

TEST(SocketCanLoop, OdometryFollowsTheEncodersNotTheSpeeds) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  ControlLoop& loop = rig.MakeLoop();
  for (int i = 0; i < 300; ++i) {  // 3 s straight ahead at 0.2 m/s
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.2, 0.0, 0.0)));
    rig.Step();
  }
  // The pose equals FK of the wheel angles the nodes turned, within the last cycle's lag.
  WheelVector turned(4);
  for (int w = 0; w < 4; ++w) {
    const auto& cw = rig.config.drive.socketcan.wheels[w];
    turned[w] = rig.bus->node(w).position_turns() * 2 * std::numbers::pi / (cw.gear_ratio * cw.direction);
  }
  const BodyTwist moved = loop.kinematics().Forward(turned).twist;
  const Telemetry t = loop.ReadTelemetry();
  EXPECT_NEAR(t.pose.x_m, moved.vx_m_s, 0.2 * 0.02 + 1e-3);
  EXPECT_NEAR(t.pose.x_m, 0.2 * 3.0, 0.05);
}

struct FaultCase {
  const char* name;
  CanProtocol protocol;
  std::function<void(CanRig&)> inject;
  NodeFault expected;
  int wheel;  // the wheel reported (0 for a bus-wide fault)
  DriveFault drive_fault;
};

can::Frame ErrorFrame(std::uint32_t cls, std::uint8_t crtl = 0) {
  can::Frame f{};
  f.can_id = CAN_ERR_FLAG | cls;
  f.len = 8;
  f.data[1] = crtl;
  return f;
}

class SocketCanFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(SocketCanFault, StopsEveryWheelWithinTwoCanCyclesAndNamesWheelAndReason) {
  const FaultCase& c = GetParam();
  CanRig rig(CanConfig(c.protocol));
  ControlLoop& loop = rig.MakeLoop();
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.5)));
    rig.Step();
  }
  c.inject(rig);
  double detected_s = -1.0;
  for (int i = 0; i < 200 && detected_s < 0.0; ++i) {
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.5)));  // the commander keeps asking
    rig.Step();
    for (std::size_t w = 0; w < 4; ++w) {
      if (rig.drive->node(w).phase() == NodePhase::kFault) detected_s = rig.clock_s;
    }
  }
  ASSERT_GE(detected_s, 0.0) << "no fault detected";
  const double detected_loop_s = rig.loop_time_s;
  rig.bus->ClearLog();
  for (int i = 0; i < 2; ++i) {
    (void)loop.TrySubmit(TwistCommand(0.3, 0.0, 0.5));
    rig.Step();
  }
  // Every velocity frame after detection (two CAN cycles) is zero, for every wheel.
  int frames = 0;
  for (const auto& l : rig.Received()) {
    const double v = CommandIn(l.frame, c.protocol);
    if (std::isnan(v)) continue;
    EXPECT_EQ(v, 0.0) << "id 0x" << std::hex << l.frame.can_id;
    ++frames;
  }
  if (c.expected != NodeFault::kTxFailed) {
    EXPECT_GE(frames, 4) << "the zero commands went out";
  }
  const Telemetry t = loop.ReadTelemetry();
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.reason, Reason::kDriveFault);
  EXPECT_EQ(t.fault_wheel, c.wheel);
  EXPECT_EQ(t.fault, c.drive_fault);
  ASSERT_NE(t.wheels[c.wheel].fault_detail, nullptr);
  EXPECT_STREQ(t.wheels[c.wheel].fault_detail, can::NodeFaultName(c.expected));
  for (int w = 0; w < 4; ++w) EXPECT_EQ(t.wheels[w].command_rad_s, 0.0) << w;
  EXPECT_EQ(rig.drive->node(c.wheel).fault(), c.expected);
  const std::string summary = rig.drive->FaultSummary();
  EXPECT_NE(summary.find(can::NodeFaultName(c.expected)), std::string::npos) << summary;
  // Motion stays refused.
  EXPECT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
  rig.Step();
  EXPECT_EQ(loop.ReadTelemetry().mode, Mode::kFault);
  (void)detected_loop_s;
}

FaultCase OdriveCase(const char* name, std::function<void(CanRig&)> inject, NodeFault f, int wheel, DriveFault df) {
  return {name, CanProtocol::kOdrive, std::move(inject), f, wheel, df};
}
FaultCase CiaCase(const char* name, std::function<void(CanRig&)> inject, NodeFault f, int wheel, DriveFault df) {
  return {name, CanProtocol::kCia402, std::move(inject), f, wheel, df};
}

INSTANTIATE_TEST_SUITE_P(
    Faults, SocketCanFault,
    ::testing::Values(
        OdriveCase("OdriveHeartbeatLost", [](CanRig& r) { r.bus->node(2).faults.heartbeat_stopped = true; },
                   NodeFault::kHeartbeatLost, 2, DriveFault::kCommTimeout),
        OdriveCase("OdriveAxisError",
                   [](CanRig& r) {
                     can::sim::Outbox out;
                     r.bus->node(1).RaiseError(0x20, r.clock_s, out);  // DRV_FAULT
                   },
                   NodeFault::kDriveError, 1, DriveFault::kDriveError),
        OdriveCase("OdriveStaleFeedback", [](CanRig& r) { r.bus->node(3).faults.feedback_stopped = true; },
                   NodeFault::kStaleFeedback, 3, DriveFault::kCommTimeout),
        OdriveCase("OdriveImpossibleFeedback", [](CanRig& r) { r.bus->node(0).faults.impossible_feedback = true; },
                   NodeFault::kImpossibleFeedback, 0, DriveFault::kInvalidFeedback),
        OdriveCase("BusOff", [](CanRig& r) { r.bus->Inject(ErrorFrame(CAN_ERR_BUSOFF)); }, NodeFault::kBusOff, 0,
                   DriveFault::kCommTimeout),
        OdriveCase("NoAck", [](CanRig& r) { r.bus->Inject(ErrorFrame(CAN_ERR_ACK)); }, NodeFault::kBusError, 0,
                   DriveFault::kCommTimeout),
        OdriveCase("ErrorPassive",
                   [](CanRig& r) { r.bus->Inject(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE)); },
                   NodeFault::kBusError, 0, DriveFault::kCommTimeout),
        OdriveCase("TxQueueFull",
                   [](CanRig& r) {
                     r.bus->paused = true;  // the host's frames pile up in its TX queue
                     for (std::size_t w = 0; w < 4; ++w) r.bus->node(w).faults.watchdog_off = true;
                   },
                   NodeFault::kTxFailed, 0,
                   DriveFault::kCommTimeout),
        CiaCase("Cia402Emcy",
                [](CanRig& r) {
                  can::sim::Outbox out;
                  static_cast<can::sim::SimCia402&>(r.bus->node(2)).SendEmcy(cia402::kEmcyOutputCurrent, out);
                  for (const auto& f : out) r.bus->Inject(f);
                },
                NodeFault::kEmcy, 2, DriveFault::kDriveError),
        CiaCase("Cia402StatuswordFault",
                [](CanRig& r) { static_cast<can::sim::SimCia402&>(r.bus->node(1)).SetFaultState(); },
                NodeFault::kDriveError, 1, DriveFault::kDriveError),
        CiaCase("Cia402HeartbeatLost", [](CanRig& r) { r.bus->node(3).faults.heartbeat_stopped = true; },
                NodeFault::kHeartbeatLost, 3, DriveFault::kCommTimeout),
        CiaCase("Cia402StaleFeedback", [](CanRig& r) { r.bus->node(0).faults.feedback_stopped = true; },
                NodeFault::kStaleFeedback, 0, DriveFault::kCommTimeout),
        CiaCase("Cia402ImpossibleFeedback", [](CanRig& r) { r.bus->node(2).faults.impossible_feedback = true; },
                NodeFault::kImpossibleFeedback, 2, DriveFault::kInvalidFeedback)),
    [](const ::testing::TestParamInfo<FaultCase>& info) { return std::string(info.param.name); });

// The reset of an ODrive axis error: Clear_Errors and closed loop again; the
// state says "pending" until a heartbeat after the reset shows closed loop.
TEST(SocketCanRecovery, OdriveResetCompletesOnlyAfterTheNextHeartbeat) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  ControlLoop& loop = rig.MakeLoop();
  rig.StepFor(0.5);
  can::sim::Outbox out;
  rig.bus->node(1).RaiseError(0x20, rig.clock_s, out);
  rig.StepFor(0.3);
  ASSERT_EQ(loop.ReadTelemetry().mode, Mode::kFault);
  ASSERT_TRUE(loop.TrySubmit(SimpleCommand(CommandKind::kFaultClear)));
  rig.Step();
  Telemetry t = loop.ReadTelemetry();
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_TRUE(t.fault_reset_pending);
  EXPECT_TRUE(rig.drive->fault_reset_pending());
  // The axis is back in closed loop at once, but the host waits for its heartbeat.
  int cycles_node_enabled_host_pending = 0;
  for (int i = 0; i < 50 && loop.ReadTelemetry().mode == Mode::kFault; ++i) {
    rig.Step();
    if (rig.bus->node(1).enabled() && loop.ReadTelemetry().fault_reset_pending) ++cycles_node_enabled_host_pending;
  }
  EXPECT_GT(cycles_node_enabled_host_pending, 0);
  t = loop.ReadTelemetry();
  EXPECT_EQ(t.mode, Mode::kIdle);
  EXPECT_FALSE(t.fault_reset_pending);
  EXPECT_EQ(t.wheels[1].fault, DriveFault::kNone);
  // Motion works again.
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.2, 0.0, 0.0)));
    rig.Step();
  }
  EXPECT_EQ(loop.ReadTelemetry().mode, Mode::kMoving);
  EXPECT_GT(std::abs(rig.bus->node(1).velocity_turns_s()), 0.1);
}

TEST(SocketCanRecovery, Cia402HeartbeatLossResetsWhenTheHeartbeatIsBack) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  ControlLoop& loop = rig.MakeLoop();
  rig.StepFor(0.5);
  rig.bus->node(2).faults.heartbeat_stopped = true;
  rig.StepFor(0.6);
  ASSERT_EQ(loop.ReadTelemetry().mode, Mode::kFault);
  ASSERT_EQ(rig.drive->node(2).fault(), NodeFault::kHeartbeatLost);
  // A reset while the node is still silent does not complete; it fails after reset_timeout_s.
  ASSERT_TRUE(loop.TrySubmit(SimpleCommand(CommandKind::kFaultClear)));
  rig.StepFor(0.5);
  EXPECT_TRUE(loop.ReadTelemetry().fault_reset_pending);
  EXPECT_EQ(loop.ReadTelemetry().mode, Mode::kFault);
  rig.StepFor(2.0);
  EXPECT_FALSE(loop.ReadTelemetry().fault_reset_pending);
  EXPECT_EQ(loop.ReadTelemetry().mode, Mode::kFault);
  EXPECT_EQ(rig.drive->node(2).fault(), NodeFault::kEnableTimeout);
  // The heartbeat is back: the next reset completes.
  rig.bus->node(2).faults.heartbeat_stopped = false;
  ASSERT_TRUE(loop.TrySubmit(SimpleCommand(CommandKind::kFaultClear)));
  for (int i = 0; i < 100 && loop.ReadTelemetry().mode == Mode::kFault; ++i) rig.Step();
  EXPECT_EQ(loop.ReadTelemetry().mode, Mode::kIdle);
  EXPECT_EQ(rig.drive->node(2).phase(), NodePhase::kEnabled);
}

TEST(SocketCanRecovery, Cia402FaultResetRunsTheEnableSequenceAgain) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  ControlLoop& loop = rig.MakeLoop();
  rig.StepFor(0.3);
  can::sim::Outbox out;
  rig.bus->node(0).RaiseError(cia402::kEmcyOutputCurrent, rig.clock_s, out);
  for (const auto& f : out) rig.bus->Inject(f);
  rig.StepFor(0.2);
  ASSERT_EQ(loop.ReadTelemetry().mode, Mode::kFault);
  int fault_frames = 0;
  int fault_cw_bit7 = 0;
  for (const auto& l : rig.Received()) {
    if (can::StandardId(l.frame) == cia402::kRpdo1Base + 1 && l.time_s > rig.clock_s - 0.1) {
      ++fault_frames;
      fault_cw_bit7 |= can::GetU16(l.frame, 0) & 0x80;
      EXPECT_EQ(can::GetI32(l.frame, 2), 0);  // target zero while in fault
    }
  }
  rig.bus->ClearLog();
  ASSERT_TRUE(loop.TrySubmit(SimpleCommand(CommandKind::kFaultClear)));
  for (int i = 0; i < 100 && loop.ReadTelemetry().mode == Mode::kFault; ++i) rig.Step();
  EXPECT_EQ(loop.ReadTelemetry().mode, Mode::kIdle);
  std::vector<std::uint16_t> cws;
  for (const auto& l : rig.Received()) {
    if (can::StandardId(l.frame) != cia402::kRpdo1Base + 1) continue;
    const std::uint16_t cw = can::GetU16(l.frame, 0);
    if (cws.empty() || cws.back() != cw) cws.push_back(cw);
  }
  // Fault reset on a rising edge of bit 7 (the frames sent in fault had it
  // clear), then shutdown -> switch on -> enable operation.
  std::string seq;
  for (auto cw : cws) seq += std::to_string(cw) + " ";
  ASSERT_EQ(cws, (std::vector<std::uint16_t>{0x0080, 0x0006, 0x0007, 0x000F})) << seq;
  ASSERT_TRUE(fault_frames > 0);
  EXPECT_EQ(fault_cw_bit7, 0);
}

// The controller goes silent mid-motion (its process hangs or the cable is
// pulled): the drive-side protection configured at start-up stops every node.
TEST(SocketCanWatchdog, NodesStopWhenTheControllerGoesSilent) {
  for (CanProtocol p : {CanProtocol::kOdrive, CanProtocol::kCia402}) {
    CanRig rig(CanConfig(p));
    ControlLoop& loop = rig.MakeLoop();
    for (int i = 0; i < 100; ++i) {
      ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
      rig.Step();
    }
    for (int w = 0; w < 4; ++w) ASSERT_GT(std::abs(rig.bus->node(w).velocity_turns_s()), 0.1) << w;
    // From now on only the nodes run.
    const double silent_from = rig.clock_s;
    double stopped_at = -1.0;
    for (int i = 0; i < 200 && stopped_at < 0.0; ++i) {
      rig.clock_s += 0.01;
      rig.bus->Process(rig.clock_s);
      bool all = true;
      for (int w = 0; w < 4; ++w) {
        all = all && !rig.bus->node(w).enabled() && rig.bus->node(w).velocity_turns_s() == 0.0 && rig.bus->node(w).watchdog_tripped;
      }
      if (all) stopped_at = rig.clock_s;
    }
    ASSERT_GE(stopped_at, 0.0) << "protocol " << static_cast<int>(p);
    // Watchdog 0.3 s (plus the last controller heartbeat's age for CiA 402), then the ramp down.
    EXPECT_GT(stopped_at - silent_from, 0.3 - 0.06);
    EXPECT_LT(stopped_at - silent_from, 0.3 + 0.05 + 0.5);
    loop.Shutdown(std::chrono::milliseconds(100));
  }
}

// The controller process is killed (SIGKILL) mid-motion; the simulated nodes
// run on their own thread and clock and must all stop within the watchdog.
TEST(SocketCanWatchdog, NodesStopWhenTheControllerProcessIsKilled) {
  for (CanProtocol p : {CanProtocol::kOdrive, CanProtocol::kCia402}) {
    RobotConfig config = CanConfig(p);
    // Real time on a shared machine: tolerant host-side timeouts, a 0.5 s drive watchdog.
    config.drive.socketcan.heartbeat_lost_periods = 10;
    config.drive.socketcan.stale_feedback_cycles = 50;
    config.drive.socketcan.drive_watchdog_s = 0.5;
    auto [host, bus_end] = can::CanSocket::Pair();
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      // The controller: real clock, 100 Hz, a constant command, until killed.
      bus_end.Close();
      SocketCanDrive drive(config, std::move(host));
      try {
        drive.Start();
      } catch (...) {
        _exit(3);
      }
      DriveFeedback fb;
      const auto origin = std::chrono::steady_clock::now();
      for (int i = 1;; ++i) {
        std::this_thread::sleep_until(origin + std::chrono::milliseconds(10 * i));
        const double t = 0.01 * i;
        drive.Read(fb, t, 0.01);
        drive.Write(WheelVector::Constant(4, 10.0), t, 0.01);
      }
    }
    host.Close();
    can::sim::SimBus bus(std::move(bus_end));
    can::sim::AddNodesFromConfig(config, bus);
    bus.RunThread(0.002);
    auto moving = [&bus] {
      bool all = true;
      bus.With([&](can::sim::SimBus& b) {
        for (std::size_t w = 0; w < 4; ++w) all = all && b.node(w).enabled() && std::abs(b.node(w).velocity_turns_s()) > 1.0;
      });
      return all;
    };
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!moving() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const bool was_moving = moving();
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    const auto killed_at = std::chrono::steady_clock::now();
    bool stopped = false;
    while (!stopped && std::chrono::steady_clock::now() - killed_at < std::chrono::seconds(5)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      bus.With([&](can::sim::SimBus& b) {
        stopped = true;
        for (std::size_t w = 0; w < 4; ++w) stopped = stopped && !b.node(w).enabled() && b.node(w).velocity_turns_s() == 0.0;
      });
    }
    const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
    bus.StopThread();
    ASSERT_TRUE(was_moving) << "protocol " << static_cast<int>(p);
    EXPECT_TRUE(stopped) << "protocol " << static_cast<int>(p);
    // Generous bound (shared machine): the watchdog (0.5 s) and the ramp, not many seconds.
    EXPECT_LT(took_s, 3.0) << "protocol " << static_cast<int>(p);
    std::printf("protocol %s: every node stopped %.3f s after SIGKILL (watchdog 0.5 s)\n",
                p == CanProtocol::kOdrive ? "odrive" : "cia402", took_s);
  }
}

}  // namespace
}  // namespace mecanumd
