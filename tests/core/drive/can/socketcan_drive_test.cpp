// SocketCanDrive against simulated nodes, both protocols: bring-up and
// shutdown frame by frame, start-up failures named, velocity frames, the
// bus-load rule at config load.

#include "can_test_support.hpp"

#include "core/drive/can/cia402_node.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace mecanumd {
namespace {

using can::Frame;
using can::NodePhase;
using testing::CanConfig;
using testing::CanRig;
namespace odrive = can::odrive;
namespace cia402 = can::cia402;

std::vector<Frame> FramesFor(const std::vector<can::sim::LoggedFrame>& log, std::uint32_t node, CanProtocol protocol) {
  std::vector<Frame> out;
  for (const auto& l : log) {
    const std::uint32_t id = can::StandardId(l.frame);
    const bool mine = protocol == CanProtocol::kOdrive
                          ? odrive::NodeOf(id) == node
                          : ((id & 0x7F) == node && id != cia402::kSyncId) || (id == cia402::kNmtId && l.frame.data[1] == node);
    if (mine) out.push_back(l.frame);
  }
  return out;
}

bool SameFrame(const Frame& a, const Frame& b) {
  return a.can_id == b.can_id && a.len == b.len && std::equal(a.data, a.data + a.len, b.data);
}

TEST(SocketCanOdrive, BringUpFrameByFrame) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  rig.drive->Start();
  for (std::size_t w = 0; w < 4; ++w) {
    const auto node = static_cast<std::uint32_t>(w + 1);
    const std::vector<Frame> f = FramesFor(rig.Received(), node, CanProtocol::kOdrive);
    ASSERT_GE(f.size(), 4U);
    EXPECT_TRUE(SameFrame(f[0], odrive::SetControllerMode(node, odrive::kVelocityControl, odrive::kPassthrough)));
    EXPECT_TRUE(SameFrame(f[1], odrive::ClearErrors(node, odrive::Firmware::k06)));
    EXPECT_TRUE(SameFrame(f[2], odrive::SetInputVel(node, 0.0F)));
    EXPECT_TRUE(SameFrame(f[3], odrive::SetAxisState(node, odrive::kClosedLoopControl)));
    // Then only zero velocity until enabled: no motion during bring-up.
    for (std::size_t k = 4; k < f.size(); ++k) EXPECT_TRUE(SameFrame(f[k], odrive::SetInputVel(node, 0.0F))) << k;
    EXPECT_EQ(rig.drive->node(w).phase(), NodePhase::kEnabled);
    auto& sim = static_cast<can::sim::SimOdrive&>(rig.bus->node(w));
    EXPECT_TRUE(sim.enabled());
    EXPECT_EQ(sim.control_mode(), odrive::kVelocityControl);
    EXPECT_EQ(sim.input_mode(), odrive::kPassthrough);
  }
}

TEST(SocketCanOdrive, ShutdownZeroesWaitsThenIdles) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  rig.drive->Start();
  WheelVector cmd = WheelVector::Constant(4, 20.0);
  DriveFeedback fb;
  for (int i = 0; i < 100; ++i) {  // 1 s of motion
    rig.drive->Read(fb, i * 0.01, 0.01);
    rig.drive->Write(cmd, i * 0.01, 0.01);
    rig.clock_s = rig.drive->NodeTime(i * 0.01);
    rig.bus->Process(rig.clock_s);
  }
  ASSERT_GT(std::abs(rig.bus->node(3).velocity_turns_s()), 1.0);
  const double stop_from = rig.clock_s + 1e-9;
  EXPECT_TRUE(rig.drive->Stop(std::chrono::milliseconds(2000)));
  for (std::size_t w = 0; w < 4; ++w) {
    const auto node = static_cast<std::uint32_t>(w + 1);
    const std::vector<Frame> f = FramesFor(rig.Received(stop_from), node, CanProtocol::kOdrive);
    ASSERT_GE(f.size(), 3U);
    // Zero first, for as long as the wheel turns; then IDLE once.
    std::size_t k = 0;
    while (k < f.size() && SameFrame(f[k], odrive::SetInputVel(node, 0.0F))) ++k;
    ASSERT_GE(k, 2U) << "wheel " << w << " first id " << std::hex << f[0].can_id << " " << int(f[0].data[0]) << " " << int(f[0].data[3]);
    ASSERT_LT(k, f.size());
    EXPECT_TRUE(SameFrame(f[k], odrive::SetAxisState(node, odrive::kIdle)));
    auto& sim = static_cast<can::sim::SimOdrive&>(rig.bus->node(w));
    EXPECT_EQ(sim.axis_state(), odrive::kIdle);
    EXPECT_LT(std::abs(sim.velocity_turns_s()), 0.05 * rig.config.drive.socketcan.wheels[w].gear_ratio);
    EXPECT_EQ(rig.drive->node(w).phase(), NodePhase::kDisabled);
  }
}

TEST(SocketCanCia402, BringUpFrameByFrame) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  rig.drive->Start();
  for (std::size_t w = 0; w < 4; ++w) {
    const auto node = static_cast<std::uint8_t>(w + 1);
    const std::vector<Frame> f = FramesFor(rig.Received(), node, CanProtocol::kCia402);
    const auto& host = static_cast<const can::Cia402Node&>(rig.drive->node(w));
    std::size_t k = 0;
    ASSERT_GT(f.size(), host.sdo_step_count() + 5);
    EXPECT_TRUE(SameFrame(f[k++], cia402::Nmt(cia402::NmtCommand::kEnterPreOperational, node)));
    for (std::size_t s = 0; s < host.sdo_step_count(); ++s) {
      const can::SdoStep& step = host.sdo_step(s);
      EXPECT_TRUE(SameFrame(f[k++], cia402::SdoWrite(node, step.index, step.subindex, step.value, step.size_bytes))) << s;
    }
    EXPECT_TRUE(SameFrame(f[k++], cia402::Nmt(cia402::NmtCommand::kStart, node)));
    // The controlword walks shutdown -> switch on -> enable operation, target 0.
    std::vector<std::uint16_t> cws;
    for (; k < f.size(); ++k) {
      ASSERT_EQ(can::StandardId(f[k]), cia402::kRpdo1Base + node);
      EXPECT_EQ(can::GetI32(f[k], 2), 0);
      const std::uint16_t cw = can::GetU16(f[k], 0);
      if (cws.empty() || cws.back() != cw) cws.push_back(cw);
    }
    EXPECT_EQ(cws, (std::vector<std::uint16_t>{0x0006, 0x0007, 0x000F}));
    auto& sim = static_cast<can::sim::SimCia402&>(rig.bus->node(w));
    EXPECT_EQ(sim.state(), cia402::State402::kOperationEnabled);
    EXPECT_EQ(sim.nmt_state(), cia402::NmtState::kOperational);
    EXPECT_EQ(sim.Object(0x6060, 0), 3U);
    EXPECT_EQ(sim.Object(0x1017, 0), 100U);
    EXPECT_EQ(sim.Object(0x1016, 1), (127U << 16) | 300U);  // consumer of the controller's heartbeat
    EXPECT_EQ(sim.Object(0x6007, 0), 3U);
    EXPECT_EQ(rig.drive->node(w).phase(), NodePhase::kEnabled);
  }
  // SYNC every CAN cycle and the controller's heartbeat every 50 ms.
  int syncs = 0;
  int heartbeats = 0;
  for (const auto& l : rig.Received()) {
    syncs += can::StandardId(l.frame) == cia402::kSyncId && l.frame.len == 0;
    heartbeats += can::StandardId(l.frame) == 0x77F && l.frame.len == 1 && l.frame.data[0] == 5;
  }
  const double seconds = rig.clock_s;
  EXPECT_NEAR(syncs, seconds * 100, 2);
  EXPECT_NEAR(heartbeats, seconds * 20, 2);
}

TEST(SocketCanCia402, ShutdownTargetZeroThenShutdownThenPreOperational) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  rig.drive->Start();
  DriveFeedback fb;
  for (int i = 0; i < 100; ++i) {
    rig.drive->Read(fb, i * 0.01, 0.01);
    rig.drive->Write(WheelVector::Constant(4, 10.0), i * 0.01, 0.01);
    rig.bus->Process(rig.clock_s = rig.drive->NodeTime(i * 0.01));
  }
  const double stop_from = rig.clock_s + 1e-9;
  EXPECT_TRUE(rig.drive->Stop(std::chrono::milliseconds(2000)));
  for (std::size_t w = 0; w < 4; ++w) {
    const auto node = static_cast<std::uint8_t>(w + 1);
    const std::vector<Frame> f = FramesFor(rig.Received(stop_from), node, CanProtocol::kCia402);
    std::size_t k = 0;
    while (k < f.size() && SameFrame(f[k], cia402::Rpdo1(node, 0x000F, 0))) ++k;
    ASSERT_GE(k, 2U);
    ASSERT_LT(k, f.size());
    EXPECT_TRUE(SameFrame(f[k], cia402::Rpdo1(node, 0x0006, 0)));
    EXPECT_TRUE(SameFrame(f.back(), cia402::Nmt(cia402::NmtCommand::kEnterPreOperational, node)));
    auto& sim = static_cast<can::sim::SimCia402&>(rig.bus->node(w));
    EXPECT_EQ(sim.state(), cia402::State402::kReadyToSwitchOn);
    EXPECT_EQ(sim.nmt_state(), cia402::NmtState::kPreOperational);
    EXPECT_EQ(sim.velocity_turns_s(), 0.0);
  }
}

std::string StartError(CanRig& rig) {
  try {
    rig.drive->Start();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(SocketCanStartup, NamesASilentNode) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  rig.bus->node(2).faults.silent = true;
  const std::string m = StartError(rig);
  EXPECT_NE(m.find("wheel \"" + rig.config.wheels[2].name + "\" (node 3)"), std::string::npos) << m;
  EXPECT_NE(m.find("no heartbeat"), std::string::npos) << m;
  EXPECT_NE(m.find("not configured within 3"), std::string::npos) << m;
  EXPECT_NEAR(rig.clock_s, 3.0, 0.05);  // it waited the timeout, not forever
}

TEST(SocketCanStartup, NamesAnOdriveThatRefusesToEnableWithItsError) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  rig.bus->node(1).faults.refuse_enable_error = 0x10;  // BAD_CONFIG
  const std::string m = StartError(rig);
  EXPECT_NE(m.find("(node 2)"), std::string::npos) << m;
  EXPECT_NE(m.find("enable_refused (code 0x10)"), std::string::npos) << m;
  EXPECT_NE(m.find("last axis state 1 (idle)"), std::string::npos) << m;
  // The others came up and were disabled again.
  for (std::size_t w : {0U, 2U, 3U}) EXPECT_FALSE(rig.bus->node(w).enabled()) << w;
}

TEST(SocketCanStartup, NamesACia402DriveStuckInSwitchOnDisabled) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  rig.bus->node(3).faults.refuse_enable_error = 1;
  const std::string m = StartError(rig);
  EXPECT_NE(m.find("(node 4): phase enabling"), std::string::npos) << m;
  EXPECT_NE(m.find("last state switch_on_disabled (statusword 0x250)"), std::string::npos) << m;
  EXPECT_NE(m.find("not enabled within 3"), std::string::npos) << m;
}

TEST(SocketCanStartup, NamesARefusedSdoWrite) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  rig.bus->node(0).faults.reject_sdo_index = 0x6007;
  const std::string m = StartError(rig);
  EXPECT_NE(m.find("(node 1)"), std::string::npos) << m;
  EXPECT_NE(m.find("config_refused (code 0x600700)"), std::string::npos) << m;
}

TEST(SocketCanStartup, ASlowEnableWithinTheTimeoutStartsBeyondItFails) {
  for (CanProtocol p : {CanProtocol::kOdrive, CanProtocol::kCia402}) {
    CanRig slow(CanConfig(p));
    slow.bus->node(0).faults.enable_delay_s = 1.5;
    EXPECT_NO_THROW(slow.drive->Start());
    EXPECT_TRUE(slow.bus->node(0).enabled());
    CanRig too_slow(CanConfig(p));
    too_slow.bus->node(0).faults.enable_delay_s = 5.0;
    const std::string m = StartError(too_slow);
    EXPECT_NE(m.find("(node 1): phase enabling"), std::string::npos) << m;
  }
}

// Sends `cmd` for `cycles` CAN cycles at divider 1; returns the last Set_Input_Vel / RPDO per node.
template <typename F>
void RunCycles(CanRig& rig, const WheelVector& cmd, int cycles, F&& each) {
  DriveFeedback fb;
  for (int i = 0; i < cycles; ++i) {
    const double t = rig.loop_time_s += 0.01;
    rig.drive->Read(fb, t, 0.01);
    rig.drive->Write(cmd, t, 0.01);
    rig.bus->Process(rig.clock_s = rig.drive->NodeTime(t));
    each(fb);
  }
}

TEST(SocketCanFrames, WheelSpeedsBecomeOdriveTurnsWithGearAndSign) {
  CanRig rig(CanConfig(CanProtocol::kOdrive));
  rig.drive->Start();
  WheelVector cmd(4);
  cmd << 2.0 * std::numbers::pi, 1.0, -3.0, 0.5;
  rig.bus->ClearLog();
  RunCycles(rig, cmd, 1, [](const DriveFeedback&) {});
  const double gears[] = {1.0, 2.0, 5.0, 10.0};
  const int dirs[] = {1, -1, 1, -1};
  for (std::uint32_t w = 0; w < 4; ++w) {
    const auto f = FramesFor(rig.Received(), w + 1, CanProtocol::kOdrive);
    ASSERT_EQ(f.size(), 1U);
    EXPECT_EQ(f[0].can_id, odrive::Id(w + 1, odrive::kSetInputVel));
    const float expected = static_cast<float>(cmd[w] * gears[w] * dirs[w] / (2.0 * std::numbers::pi));
    EXPECT_TRUE(SameFrame(f[0], odrive::SetInputVel(w + 1, expected))) << w;
  }
  // Wheel 0: one wheel turn per second, gear 1, +1 -> exactly 1.0 turns/s = 00 00 80 3F.
  const auto f0 = FramesFor(rig.Received(), 1, CanProtocol::kOdrive)[0];
  EXPECT_EQ(std::vector<int>(f0.data, f0.data + 4), (std::vector<int>{0x00, 0x00, 0x80, 0x3F}));
}

TEST(SocketCanFrames, WheelSpeedsBecomeCia402DeviceUnits) {
  CanRig rig(CanConfig(CanProtocol::kCia402));
  rig.drive->Start();
  WheelVector cmd(4);
  cmd << 2.0 * std::numbers::pi, 1.0, -3.0, 0.5;
  rig.bus->ClearLog();
  RunCycles(rig, cmd, 1, [](const DriveFeedback&) {});
  const double gears[] = {1.0, 2.0, 5.0, 10.0};
  const int dirs[] = {1, -1, 1, -1};
  for (std::uint8_t w = 0; w < 4; ++w) {
    const auto f = FramesFor(rig.Received(), w + 1, CanProtocol::kCia402);
    ASSERT_EQ(f.size(), 1U);
    const auto units = static_cast<std::int32_t>(std::lround(cmd[w] * gears[w] * dirs[w] / (2.0 * std::numbers::pi) * 1000.0));
    EXPECT_TRUE(SameFrame(f[0], cia402::Rpdo1(w + 1, 0x000F, units))) << w << " " << units;
  }
  EXPECT_EQ(can::GetI32(FramesFor(rig.Received(), 1, CanProtocol::kCia402)[0], 2), 1000);  // 1 turn/s = 1000 mturn/s
  // RPDOs first, then one SYNC.
  const auto all = rig.Received();
  ASSERT_GE(all.size(), 5U);
  EXPECT_EQ(can::StandardId(all[4].frame), cia402::kSyncId);
}

TEST(SocketCanFeedback, SpeedsAndPositionsComeBackInWheelUnits) {
  for (CanProtocol p : {CanProtocol::kOdrive, CanProtocol::kCia402}) {
    CanRig rig(CanConfig(p));
    rig.drive->Start();
    WheelVector cmd(4);
    cmd << 3.0, -2.0, 1.0, 0.5;
    DriveFeedback last;
    const double p0 = rig.drive->node(1).position_rad();
    RunCycles(rig, cmd, 200, [&](const DriveFeedback& fb) { last = fb; });
    for (int w = 0; w < 4; ++w) {
      EXPECT_NEAR(last.speed_rad_s[w], cmd[w], 0.01) << "protocol " << static_cast<int>(p) << " wheel " << w;
      EXPECT_EQ(last.fault[w], DriveFault::kNone);
    }
    // Wheel 1 (gear 2, mirrored): the wheel angle follows the command, from the drive's positions.
    const double turned = last.position_rad[1] - p0;
    EXPECT_NEAR(turned, -2.0 * 2.0, 0.1);  // about 2 s at -2 rad/s, less the ramp
    const double sim_turns = rig.bus->node(1).position_turns();
    // The drive's angle lags the node's by the feedback delay (one or two CAN cycles).
    EXPECT_NEAR(last.position_rad[1], sim_turns * 2.0 * std::numbers::pi / (2.0 * -1), 3 * 0.01 * 2.0);
  }
}

TEST(SocketCanFrames, VelocityFramesGoOutAtTheCanRateNotTheLoopRate) {
  CanRig rig(CanConfig(CanProtocol::kOdrive, 1000.0, 100.0));
  rig.MakeLoop();
  EXPECT_EQ(rig.drive->divider(), 10);
  rig.bus->ClearLog();
  rig.StepFor(1.0);
  const auto f = FramesFor(rig.Received(), 1, CanProtocol::kOdrive);
  EXPECT_NEAR(static_cast<double>(f.size()), 100.0, 1.0);
  for (std::size_t k = 1; k < f.size(); ++k) EXPECT_EQ(f[k].can_id, odrive::Id(1, odrive::kSetInputVel));
}

nlohmann::json SocketCanJson(double loop_hz, double can_hz, int bitrate = 1000000) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "wheels": [
      {"name": "fl", "x_m": 0.2, "y_m": 0.2, "gamma_deg": -45, "radius_m": 0.05, "max_wheel_speed_rad_s": 30},
      {"name": "fr", "x_m": 0.2, "y_m": -0.2, "gamma_deg": 45, "radius_m": 0.05, "max_wheel_speed_rad_s": 30},
      {"name": "rl", "x_m": -0.2, "y_m": 0.2, "gamma_deg": 45, "radius_m": 0.05, "max_wheel_speed_rad_s": 30},
      {"name": "rr", "x_m": -0.2, "y_m": -0.2, "gamma_deg": -45, "radius_m": 0.05, "max_wheel_speed_rad_s": 30}],
    "drive": {"kind": "socketcan", "socketcan": {"interface": "can0", "protocol": "odrive",
      "wheels": [{"node_id": 0}, {"node_id": 1, "direction": -1}, {"node_id": 2}, {"node_id": 3, "direction": -1}]}}})");
  j["loop"]["rate_hz"] = loop_hz;
  j["drive"]["socketcan"]["can_rate_hz"] = can_hz;
  j["drive"]["socketcan"]["bitrate"] = bitrate;
  return j;
}

TEST(SocketCanConfig, BusLoadAboveEightyPercentIsRefusedWithItsFigure) {
  try {
    (void)ConfigFromJson(SocketCanJson(1000, 1000), "robot.json");
    FAIL() << "accepted a 108% bus load";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "/drive/socketcan/can_rate_hz");
    const std::string m = e.what();
    EXPECT_NE(m.find("robot.json: /drive/socketcan/can_rate_hz: bus load 108.5% exceeds 80%"), std::string::npos) << m;
    EXPECT_NE(m.find("8040.0 frames/s"), std::string::npos) << m;
  }
  // 500 Hz on 1 Mbit/s: 54% -> fine; on 500 kbit/s: 108% -> refused.
  EXPECT_NO_THROW((void)ConfigFromJson(SocketCanJson(1000, 500), "robot.json"));
  EXPECT_THROW((void)ConfigFromJson(SocketCanJson(1000, 500, 500000), "robot.json"), ConfigError);
  const RobotConfig ok = ConfigFromJson(SocketCanJson(1000, 100), "robot.json");
  EXPECT_EQ(ok.drive.socketcan.wheels[3].direction, -1);
  // The effective config round-trips.
  EXPECT_EQ(ConfigFromJson(ConfigToJson(ok), "again"), ok);
}

TEST(SocketCanConfig, BadValuesNameTheirPath) {
  auto expect_path = [](nlohmann::json j, const std::string& path) {
    try {
      (void)ConfigFromJson(j, "robot.json");
      ADD_FAILURE() << "accepted " << j["drive"].dump();
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.path(), path) << e.what();
    }
  };
  expect_path(SocketCanJson(1000, 300), "/drive/socketcan/can_rate_hz");  // 1000/300 is not whole
  nlohmann::json j = SocketCanJson(1000, 100);
  j["drive"]["socketcan"]["wheels"][2]["node_id"] = 1;
  expect_path(j, "/drive/socketcan/wheels/2/node_id");  // duplicate
  j = SocketCanJson(1000, 100);
  j["drive"]["socketcan"]["wheels"][1]["direction"] = 0;
  expect_path(j, "/drive/socketcan/wheels/1/direction");
  j = SocketCanJson(1000, 100);
  j["drive"]["socketcan"]["wheels"][0]["node_id"] = 64;  // ODrive ids are 6 bits
  expect_path(j, "/drive/socketcan/wheels/0/node_id");
  j = SocketCanJson(1000, 100);
  j["drive"]["socketcan"]["wheels"].erase(3);
  expect_path(j, "/drive/socketcan/wheels");
  j = SocketCanJson(1000, 100);
  j["drive"]["socketcan"]["protocol"] = "canopen";
  expect_path(j, "/drive/socketcan/protocol");
  j = SocketCanJson(1000, 100);
  j["drive"]["socketcan"]["drive_watchdog_s"] = 0.05;  // not above twice the controller's heartbeat
  expect_path(j, "/drive/socketcan/drive_watchdog_s");
  j = SocketCanJson(1000, 100);
  j["drive"]["socketcan"]["gear_ratio"] = 2;  // per wheel, not per bus
  expect_path(j, "/drive/socketcan/gear_ratio");
  j = SocketCanJson(1000, 100);
  j["drive"].erase("socketcan");
  expect_path(j, "/drive/socketcan");
}

}  // namespace
}  // namespace mecanumd
