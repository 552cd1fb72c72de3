// The drive lifecycle on the SocketCAN backend, driven by the loop through
// the seam: a slow enable polled each cycle (activating -> active) or timing
// out (error, enable_timeout); a CiA 402 drive that reboots is a fault, and
// its reset configures it again (SDO set-up, NMT start) before enabling;
// the CAN counters reach the state.

#include "can_test_support.hpp"
#include "core/drive/can/cia402_node.hpp"
#include "loop_test_support.hpp"

#include <gtest/gtest.h>

#include <linux/can/error.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace mecanumd {
namespace {

using testing::CanConfig;
using testing::CanRig;
using testing::SimpleCommand;
using testing::TwistCommand;
namespace cia402 = can::cia402;

// Any host frame carrying a non-zero velocity command.
bool MovesAWheel(const can::Frame& f, CanProtocol p) {
  const double v = testing::CommandIn(f, p);
  return !std::isnan(v) && v != 0.0;
}

TEST(SocketCanLifecycle, ASlowEnableIsPolledByTheLoopAndHoldsZeroUntilActive) {
  for (CanProtocol p : {CanProtocol::kOdrive, CanProtocol::kCia402}) {
    SCOPED_TRACE(p == CanProtocol::kOdrive ? "odrive" : "cia402");
    CanRig rig(CanConfig(p));
    for (std::size_t i = 0; i < rig.bus->node_count(); ++i) rig.bus->node(i).faults.enable_delay_s = 0.4;
    ControlLoop& loop = rig.MakeLoop(ControlLoop::Activation::kInLoop);
    EXPECT_EQ(loop.ReadTelemetry().drive_state, DriveLifecycle::kActivating);
    rig.bus->ClearLog();
    for (int i = 0; i < 30; ++i) {  // 0.3 s: still enabling
      ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
      rig.Step();
    }
    Telemetry t = loop.ReadTelemetry();
    EXPECT_EQ(t.drive_state, DriveLifecycle::kActivating);
    EXPECT_NE(t.mode, Mode::kFault);
    for (const auto& l : rig.Received()) EXPECT_FALSE(MovesAWheel(l.frame, p));
    for (int i = 0; i < 100 && loop.ReadTelemetry().drive_state == DriveLifecycle::kActivating; ++i) {
      ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
      rig.Step();
    }
    EXPECT_EQ(loop.ReadTelemetry().drive_state, DriveLifecycle::kActive);
    for (int i = 0; i < 30; ++i) {
      ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
      rig.Step();
    }
    t = loop.ReadTelemetry();
    EXPECT_EQ(t.mode, Mode::kMoving);
    EXPECT_GT(std::abs(t.wheels[0].measured_rad_s), 0.5);
  }
}

TEST(SocketCanLifecycle, AnEnableBeyondTheTimeoutInTheLoopIsAFaultNamingTheWheel) {
  RobotConfig c = CanConfig(CanProtocol::kOdrive);
  c.drive.socketcan.startup_timeout_s = 0.3;
  CanRig rig(c);
  rig.bus->node(2).faults.enable_delay_s = 5.0;
  ControlLoop& loop = rig.MakeLoop(ControlLoop::Activation::kInLoop);
  rig.StepFor(0.4);
  const Telemetry t = loop.ReadTelemetry();
  EXPECT_EQ(t.drive_state, DriveLifecycle::kError);
  EXPECT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.fault_wheel, 2);
  ASSERT_NE(t.wheels[2].fault_detail, nullptr);
  EXPECT_STREQ(t.wheels[2].fault_detail, "enable_timeout");
  EXPECT_EQ(t.wheels[0].fault, DriveFault::kNone);  // the others came up
}

// A CiA 402 drive reboots mid-motion (power dip, its own watchdog): its
// object dictionary is back at the defaults, so re-enabling it without the
// set-up would leave it without PDOs or heartbeat consumer.
TEST(SocketCanLifecycle, Cia402RebootIsAFaultAndTheResetRedoesTheSetupBeforeEnabling) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  ControlLoop& loop = rig.MakeLoop();
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
    rig.Step();
  }
  ASSERT_EQ(loop.ReadTelemetry().mode, Mode::kMoving);
  auto& node = static_cast<can::sim::SimCia402&>(rig.bus->node(1));  // wheel 1, node id 2
  ASSERT_EQ(node.boots(), 1);
  node.Reboot();
  const double rebooted_s = rig.clock_s;
  // The boot-up message goes out at the node's next step; two CAN cycles later every wheel is stopped.
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
    rig.Step();
  }
  Telemetry t = loop.ReadTelemetry();
  ASSERT_EQ(t.mode, Mode::kFault);
  EXPECT_EQ(t.fault_wheel, 1);
  ASSERT_NE(t.wheels[1].fault_detail, nullptr);
  EXPECT_STREQ(t.wheels[1].fault_detail, "drive_rebooted");
  EXPECT_EQ(t.drive_state, DriveLifecycle::kError);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(t.wheels[i].command_rad_s, 0.0) << i;
  for (const auto& l : rig.Received(rebooted_s + 2 * rig.can_period_s + 1e-9)) EXPECT_FALSE(MovesAWheel(l.frame, CanProtocol::kCia402));
  EXPECT_EQ(node.Object(0x1016, 1), 0U);  // the reboot cleared the heartbeat consumer

  rig.bus->ClearLog();
  ASSERT_TRUE(loop.TrySubmit(SimpleCommand(CommandKind::kFaultClear)));
  rig.Step();
  EXPECT_EQ(loop.ReadTelemetry().drive_state, DriveLifecycle::kResetting);
  EXPECT_TRUE(loop.ReadTelemetry().fault_reset_pending);
  for (int i = 0; i < 300 && loop.ReadTelemetry().mode == Mode::kFault; ++i) rig.Step();
  t = loop.ReadTelemetry();
  ASSERT_EQ(t.mode, Mode::kIdle);
  EXPECT_EQ(t.drive_state, DriveLifecycle::kActive);

  // Frame by frame for node 2: enter pre-operational, every set-up SDO write
  // in start-up order, NMT start, then the enable sequence.
  const auto& host = static_cast<const can::Cia402Node&>(rig.drive->node(1));
  std::vector<can::Frame> to_node;
  for (const auto& l : rig.Received()) {
    const std::uint32_t id = can::StandardId(l.frame);
    const bool nmt_for_node = id == cia402::kNmtId && l.frame.data[1] == 2;
    if (nmt_for_node || id == 0x602 || id == cia402::kRpdo1Base + 2) to_node.push_back(l.frame);
  }
  std::size_t k = 0;
  ASSERT_GT(to_node.size(), host.sdo_step_count() + 2);
  // Zero-target RPDOs may go out before the set-up starts (the fault cycle).
  while (k < to_node.size() && can::StandardId(to_node[k]) == cia402::kRpdo1Base + 2) {
    EXPECT_EQ(can::GetI32(to_node[k], 2), 0);
    ++k;
  }
  ASSERT_LT(k, to_node.size());
  EXPECT_EQ(can::StandardId(to_node[k]), cia402::kNmtId);
  EXPECT_EQ(to_node[k].data[0], static_cast<std::uint8_t>(cia402::NmtCommand::kEnterPreOperational));
  ++k;
  for (std::size_t s = 0; s < host.sdo_step_count(); ++s, ++k) {
    const can::SdoStep& step = host.sdo_step(s);
    const can::Frame want = cia402::SdoWrite(2, step.index, step.subindex, step.value, step.size_bytes);
    ASSERT_LT(k, to_node.size());
    EXPECT_EQ(can::StandardId(to_node[k]), can::StandardId(want)) << "step " << s;
    EXPECT_TRUE(std::equal(to_node[k].data, to_node[k].data + 8, want.data)) << "step " << s;
  }
  ASSERT_LT(k, to_node.size());
  EXPECT_EQ(can::StandardId(to_node[k]), cia402::kNmtId);
  EXPECT_EQ(to_node[k].data[0], static_cast<std::uint8_t>(cia402::NmtCommand::kStart));
  std::vector<std::uint16_t> cws;
  for (++k; k < to_node.size(); ++k) {
    if (can::StandardId(to_node[k]) != cia402::kRpdo1Base + 2) continue;
    const std::uint16_t cw = can::GetU16(to_node[k], 0);
    if (cws.empty() || cws.back() != cw) cws.push_back(cw);
  }
  EXPECT_EQ(cws, (std::vector<std::uint16_t>{0x0006, 0x0007, 0x000F}));
  EXPECT_EQ(node.Object(0x6060, 0), 3U);
  EXPECT_NE(node.Object(0x1016, 1), 0U);  // the drive-side watchdog is back

  // And it moves again.
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.3, 0.0, 0.0)));
    rig.Step();
  }
  t = loop.ReadTelemetry();
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_TRUE(node.enabled());
  EXPECT_GT(std::abs(node.velocity_turns_s()), 0.1);
}

TEST(SocketCanLifecycle, CanCountersReachTheState) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  ControlLoop& loop = rig.MakeLoop();
  rig.StepFor(0.2);
  Telemetry t = loop.ReadTelemetry();
  ASSERT_TRUE(t.bus.present);
  EXPECT_GT(t.bus.tx_frames, 0U);
  EXPECT_GT(t.bus.rx_frames, 0U);
  EXPECT_GT(t.bus.bus_cycles, 0U);
  EXPECT_EQ(t.bus.heartbeat_timeouts[3], 0U);
  const std::uint64_t tx = t.bus.tx_frames;
  rig.bus->node(3).faults.heartbeat_stopped = true;
  rig.StepFor(0.5);
  t = loop.ReadTelemetry();
  EXPECT_GT(t.bus.tx_frames, tx);
  EXPECT_EQ(t.bus.heartbeat_timeouts[3], 1U);
  EXPECT_EQ(t.bus.heartbeat_timeouts[0], 0U);
  // Bus-off from the controller's error frame: counted.
  can::Frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  err.len = CAN_ERR_DLC;
  rig.bus->Inject(err);
  rig.Step();
  rig.Step();
  t = loop.ReadTelemetry();
  EXPECT_EQ(t.bus.bus_off, 1U);
  EXPECT_GE(t.bus.error_frames, 1U);
}

}  // namespace
}  // namespace mecanumd
