// Byte-level checks of the ODrive CAN Simple and CiA 402 frames, the unit
// conversion and the bus-load arithmetic, against worked examples.

#include "core/drive/can/bus_load.hpp"
#include "core/drive/can/cia402_protocol.hpp"
#include "core/drive/can/odrive_protocol.hpp"
#include "core/drive/can/wheel_scale.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <string>
#include <vector>

namespace mecanumd::can {
namespace {

std::vector<int> Bytes(const Frame& f) { return std::vector<int>(f.data, f.data + f.len); }
std::vector<int> B(std::initializer_list<int> v) { return v; }

TEST(OdriveFrames, SetInputVelNode3Plus2p5TurnsPerSecond) {
  const Frame f = odrive::SetInputVel(3, 2.5F, 0.0F);
  EXPECT_EQ(f.can_id, 0x06DU);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(Bytes(f), B({0x00, 0x00, 0x20, 0x40, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(Bytes(odrive::SetInputVel(3, -2.5F)), B({0x00, 0x00, 0x20, 0xC0, 0, 0, 0, 0}));
}

TEST(OdriveFrames, SetInputVelWithTorqueFeedForward) {
  const Frame f = odrive::SetInputVel(0, 1.0F, 0.1F);
  EXPECT_EQ(f.can_id, 0x00DU);
  EXPECT_EQ(Bytes(f), B({0x00, 0x00, 0x80, 0x3F, 0xCD, 0xCC, 0xCC, 0x3D}));
}

TEST(OdriveFrames, TenRadPerSecondIsTheFloatOf1p5915494Turns) {
  const WheelScale unity{1.0, 1, 1.0, 1.0};
  const Frame f = odrive::SetInputVel(0, static_cast<float>(unity.WheelRadSToMotorTurnsS(10.0)));
  EXPECT_EQ(B({f.data[0], f.data[1], f.data[2], f.data[3]}), B({0xE4, 0xB7, 0xCB, 0x3F}));
}

TEST(OdriveFrames, ModeStateClearEstopAndRequest) {
  Frame f = odrive::SetControllerMode(3, odrive::kVelocityControl, odrive::kPassthrough);
  EXPECT_EQ(f.can_id, 0x06BU);
  EXPECT_EQ(Bytes(f), B({0x02, 0, 0, 0, 0x01, 0, 0, 0}));
  EXPECT_EQ(Bytes(odrive::SetControllerMode(3, 2, odrive::kVelRamp)), B({0x02, 0, 0, 0, 0x02, 0, 0, 0}));
  f = odrive::SetAxisState(3, odrive::kClosedLoopControl);
  EXPECT_EQ(f.can_id, 0x067U);
  EXPECT_EQ(Bytes(f), B({0x08, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(Bytes(odrive::SetAxisState(3, odrive::kIdle)), B({0x01, 0, 0, 0, 0, 0, 0, 0}));
  f = odrive::ClearErrors(3, odrive::Firmware::k06);
  EXPECT_EQ(f.can_id, 0x078U);
  EXPECT_EQ(Bytes(f), B({0x00}));
  EXPECT_EQ(odrive::ClearErrors(3, odrive::Firmware::k05).len, 0);  // 0.5.x: no payload
  f = odrive::Estop(3);
  EXPECT_EQ(f.can_id, 0x062U);
  EXPECT_EQ(f.len, 0);
  f = odrive::RequestEncoderEstimates(3);
  EXPECT_EQ(f.can_id, 0x069U | CAN_RTR_FLAG);
  EXPECT_EQ(f.len, 8);  // the reply's length
}

Frame Raw(std::uint32_t id, std::initializer_list<int> bytes) {
  Frame f = MakeFrame(id, static_cast<std::uint8_t>(bytes.size()));
  std::size_t i = 0;
  for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
  return f;
}

TEST(OdriveFrames, HeartbeatDecodesPerFirmware) {
  auto hb = odrive::DecodeHeartbeat(Raw(0x061, {0, 0, 0, 0, 0x08, 0x00, 0x01, 0x00}), odrive::Firmware::k06);
  ASSERT_TRUE(hb);
  EXPECT_EQ(hb->axis_state, odrive::kClosedLoopControl);
  EXPECT_EQ(hb->axis_error, 0U);
  EXPECT_TRUE(hb->trajectory_done);
  EXPECT_FALSE(hb->any_error());
  hb = odrive::DecodeHeartbeat(Raw(0x061, {0, 0, 0, 0x01, 0x01, 0, 0, 0}), odrive::Firmware::k06);
  ASSERT_TRUE(hb);
  EXPECT_EQ(hb->axis_error, odrive::WatchdogErrorBit(odrive::Firmware::k06));
  EXPECT_EQ(hb->axis_state, odrive::kIdle);
  // 0.5.x: the watchdog bit is 0x800, and bytes 5..7 are error flags.
  hb = odrive::DecodeHeartbeat(Raw(0x061, {0x00, 0x08, 0, 0, 0x01, 0x01, 0x00, 0x81}), odrive::Firmware::k05);
  ASSERT_TRUE(hb);
  EXPECT_EQ(hb->axis_error, odrive::WatchdogErrorBit(odrive::Firmware::k05));
  EXPECT_TRUE(hb->motor_error);
  EXPECT_FALSE(hb->encoder_error);
  EXPECT_TRUE(hb->controller_error);
  EXPECT_TRUE(hb->trajectory_done);
  // 0.5.x with no error value but a flag set is still an error.
  hb = odrive::DecodeHeartbeat(Raw(0x061, {0, 0, 0, 0, 0x08, 0x00, 0x01, 0x00}), odrive::Firmware::k05);
  ASSERT_TRUE(hb);
  EXPECT_TRUE(hb->encoder_error);
  EXPECT_TRUE(hb->any_error());
  EXPECT_FALSE(odrive::DecodeHeartbeat(Raw(0x069, {0, 0, 0, 0, 8, 0, 0, 0}), odrive::Firmware::k06));
}

TEST(OdriveFrames, EncodeHeartbeatRoundTripsBothGenerations) {
  for (auto fw : {odrive::Firmware::k05, odrive::Firmware::k06}) {
    odrive::Heartbeat hb;
    hb.axis_error = 0x10;
    hb.axis_state = 8;
    hb.trajectory_done = true;
    const auto back = odrive::DecodeHeartbeat(odrive::EncodeHeartbeat(5, hb, fw), fw);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->axis_error, 0x10U);
    EXPECT_EQ(back->axis_state, 8);
    EXPECT_TRUE(back->trajectory_done);
  }
  EXPECT_EQ(Bytes(odrive::EncodeHeartbeat(3, {0, 8, 0, false, false, false, true}, odrive::Firmware::k06)),
            B({0, 0, 0, 0, 0x08, 0x00, 0x01, 0x00}));
}

TEST(OdriveFrames, EncoderEstimatesAndGetError) {
  const Frame reply = Raw(0x069, {0x00, 0x00, 0xA0, 0x3F, 0x00, 0x00, 0x20, 0x40});
  const auto e = odrive::DecodeEncoderEstimates(reply);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->pos_turns, 1.25F);
  EXPECT_EQ(e->vel_turns_s, 2.5F);
  EXPECT_EQ(Bytes(odrive::EncodeEncoderEstimates(3, {1.25F, 2.5F})), Bytes(reply));
  const auto err = odrive::DecodeError(Raw(0x063, {0, 0, 0, 0x01, 0, 0, 0, 0x01}), odrive::Firmware::k06);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->active_errors, 0x01000000U);
  EXPECT_EQ(err->disarm_reason, 0x01000000U);
  // 0.5.x has no Get_Error: 0x03 is Get_Motor_Error there.
  EXPECT_FALSE(odrive::DecodeError(Raw(0x063, {0, 0, 0, 0x01, 0, 0, 0, 0x01}), odrive::Firmware::k05));
}

TEST(Cia402Frames, NmtSyncHeartbeatAndSdo) {
  EXPECT_EQ(Bytes(cia402::Nmt(cia402::NmtCommand::kStart, 5)), B({0x01, 0x05}));
  EXPECT_EQ(cia402::Nmt(cia402::NmtCommand::kStart, 5).can_id, 0x000U);
  EXPECT_EQ(Bytes(cia402::Nmt(cia402::NmtCommand::kStart, 0)), B({0x01, 0x00}));
  const Frame sync = cia402::Sync();
  EXPECT_EQ(sync.can_id, 0x080U);
  EXPECT_EQ(sync.len, 0);
  Frame f = cia402::SdoWrite(5, 0x6060, 0, 3, 1);
  EXPECT_EQ(f.can_id, 0x605U);
  EXPECT_EQ(Bytes(f), B({0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0}));
  EXPECT_EQ(Bytes(cia402::SdoWrite(5, 0x1017, 0, 100, 2)), B({0x2B, 0x17, 0x10, 0x00, 0x64, 0, 0, 0}));
  EXPECT_EQ(Bytes(cia402::SdoWrite(5, 0x60FF, 0, 1000, 4)), B({0x23, 0xFF, 0x60, 0x00, 0xE8, 0x03, 0, 0}));
  EXPECT_EQ(cia402::SdoWrite(5, 0x1016, 1, 0, 3).data[0], 0x27);
  const auto ack = cia402::DecodeSdoReply(Raw(0x585, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 5);
  ASSERT_TRUE(ack);
  EXPECT_TRUE(ack->ok);
  EXPECT_EQ(ack->index, 0x6060);
  const auto abort = cia402::DecodeSdoReply(cia402::SdoAbort(5, 0x6007, 0, cia402::kSdoAbortNoObject), 5);
  ASSERT_TRUE(abort);
  EXPECT_FALSE(abort->ok);
  EXPECT_EQ(abort->abort_code, 0x06020000U);
  EXPECT_FALSE(cia402::DecodeSdoReply(Raw(0x586, {0x60, 0x60, 0x60, 0, 0, 0, 0, 0}), 5));  // another node
  const auto w = cia402::DecodeSdoWrite(cia402::SdoWrite(5, 0x1016, 1, 0x007F012C, 4), 5);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->index, 0x1016);
  EXPECT_EQ(w->subindex, 1);
  EXPECT_EQ(w->value, 0x007F012CU);
  EXPECT_EQ(w->size_bytes, 4);
  // 0x33: an expedited download with the reserved bit 4 set is not one (found by fuzz_can_frames).
  EXPECT_FALSE(cia402::DecodeSdoWrite(Raw(0x605, {0x33, 0x16, 0x10, 1, 0x2C, 0x01, 0x7F, 0}), 5));
  const auto hb = cia402::DecodeHeartbeat(Raw(0x705, {0x05}), 5);
  ASSERT_TRUE(hb);
  EXPECT_EQ(*hb, cia402::NmtState::kOperational);
  EXPECT_EQ(Bytes(cia402::HeartbeatFrame(0x7F, cia402::NmtState::kOperational)), B({0x05}));
  EXPECT_EQ(cia402::HeartbeatFrame(0x7F, cia402::NmtState::kOperational).can_id, 0x77FU);
}

TEST(Cia402Frames, PdosLittleEndianAndSigned) {
  Frame f = cia402::Rpdo1(5, cia402::kCwEnableOperation, 1000);
  EXPECT_EQ(f.can_id, 0x205U);
  EXPECT_EQ(Bytes(f), B({0x0F, 0x00, 0xE8, 0x03, 0x00, 0x00}));
  EXPECT_EQ(Bytes(cia402::Rpdo1(5, 0x0F, -1000)), B({0x0F, 0x00, 0x18, 0xFC, 0xFF, 0xFF}));
  const auto t = cia402::DecodeTpdo1(Raw(0x185, {0x37, 0x02, 0xDB, 0x03, 0x00, 0x00}), 5);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->statusword, 0x0237);
  EXPECT_EQ(t->velocity, 987);
  EXPECT_EQ(cia402::DecodeStatusword(t->statusword), cia402::State402::kOperationEnabled);
  const auto p = cia402::DecodeTpdo2(cia402::EncodeTpdo2(5, -123456), 5);
  ASSERT_TRUE(p);
  EXPECT_EQ(*p, -123456);
  EXPECT_EQ(cia402::EncodeTpdo2(5, 0).can_id, 0x285U);
}

TEST(Cia402Frames, EmcyDecodes) {
  const auto e = cia402::DecodeEmcy(Raw(0x085, {0x30, 0x81, 0x11, 0, 0, 0, 0, 0}), 5);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, cia402::kEmcyHeartbeatError);
  EXPECT_EQ(e->error_register, 0x11);
  EXPECT_FALSE(cia402::DecodeEmcy(cia402::Sync(), 0));  // 0x080 is SYNC, not node 0's EMCY
}

TEST(Cia402StateMachine, StatuswordMasks) {
  using S = cia402::State402;
  EXPECT_EQ(cia402::DecodeStatusword(0x0250), S::kSwitchOnDisabled);
  EXPECT_EQ(cia402::DecodeStatusword(0x0218), S::kFault);
  EXPECT_EQ(cia402::DecodeStatusword(0x021F), S::kFaultReactionActive);
  EXPECT_EQ(cia402::DecodeStatusword(0x0221), S::kReadyToSwitchOn);
  EXPECT_EQ(cia402::DecodeStatusword(0x0233), S::kSwitchedOn);
  EXPECT_EQ(cia402::DecodeStatusword(0x0207), S::kQuickStopActive);
  EXPECT_EQ(cia402::DecodeStatusword(0x0000), S::kNotReadyToSwitchOn);
  for (S s : {S::kNotReadyToSwitchOn, S::kSwitchOnDisabled, S::kReadyToSwitchOn, S::kSwitchedOn, S::kOperationEnabled,
              S::kQuickStopActive, S::kFaultReactionActive, S::kFault}) {
    EXPECT_EQ(cia402::DecodeStatusword(cia402::StatuswordFor(s)), s) << cia402::State402Name(s);
  }
  EXPECT_EQ(cia402::NextControlwordForEnabling(S::kSwitchOnDisabled), 0x0006);
  EXPECT_EQ(cia402::NextControlwordForEnabling(S::kReadyToSwitchOn), 0x0007);
  EXPECT_EQ(cia402::NextControlwordForEnabling(S::kSwitchedOn), 0x000F);
  EXPECT_EQ(cia402::NextControlwordForEnabling(S::kFault), 0x0080);
}

TEST(WheelScale, GearRatioAndDirectionAreExactAndInvertible) {
  const WheelScale s{10.0, -1, 1.0, 1.0};
  // One wheel turn per second = 10 motor turns per second, mirrored.
  EXPECT_DOUBLE_EQ(s.WheelRadSToMotorTurnsS(2.0 * std::numbers::pi), -10.0);
  EXPECT_DOUBLE_EQ(s.MotorTurnsToWheelRad(-10.0), 2.0 * std::numbers::pi);
  for (double v : {-31.4, -1.0, 0.0, 0.25, 17.0}) EXPECT_NEAR(s.MotorTurnsToWheelRad(s.WheelRadSToMotorTurnsS(v)), v, 1e-12);
}

TEST(WheelScale, Cia402DeviceUnitsRoundAndSaturate) {
  const WheelScale rpm{5.0, 1, 60.0, 4096.0};  // velocity in rpm, 4096 counts per motor turn
  // 2 pi rad/s at the wheel = 5 motor turns/s = 300 rpm.
  EXPECT_EQ(rpm.WheelRadSToDeviceVelocity(2.0 * std::numbers::pi), 300);
  EXPECT_EQ(rpm.WheelRadSToDeviceVelocity(-2.0 * std::numbers::pi), -300);
  EXPECT_NEAR(rpm.DeviceVelocityToWheelRadS(300), 2.0 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(rpm.DeviceCountsToWheelRad(4096.0 * 5.0), 2.0 * std::numbers::pi, 1e-12);
  EXPECT_EQ(rpm.WheelRadSToDeviceVelocity(1e300), 2147483647);
  EXPECT_EQ(rpm.WheelRadSToDeviceVelocity(-1e300), -2147483647 - 1);
  EXPECT_EQ(rpm.WheelRadSToDeviceVelocity(std::nan("")), 0);
}

TEST(BusLoad, FrameBitsWithWorstCaseStuffing) {
  EXPECT_EQ(WorstCaseFrameBits(8), 135);  // 111 bits + 24 stuff bits
  EXPECT_EQ(WorstCaseFrameBits(0), 55);   // 47 + 8
}

TEST(BusLoad, FourOdrivesAtOneKilohertzOverloadAMegabitBus) {
  SocketCanSettings s;
  s.protocol = CanProtocol::kOdrive;
  s.bitrate = 1000000;
  s.can_rate_hz = 1000.0;
  s.heartbeat_period_s = 0.1;
  const BusLoad at_1khz = ComputeBusLoad(s, 4);
  EXPECT_DOUBLE_EQ(at_1khz.frames_per_s, 8040.0);
  EXPECT_DOUBLE_EQ(at_1khz.bits_per_s, 8040.0 * 135);
  EXPECT_GT(at_1khz.load, 1.0);
  s.can_rate_hz = 100.0;
  const BusLoad at_100hz = ComputeBusLoad(s, 4);
  EXPECT_DOUBLE_EQ(at_100hz.frames_per_s, 840.0);  // the notes' estimate
  EXPECT_NEAR(at_100hz.load, 0.1134, 1e-4);
}

TEST(BusLoad, Cia402CountsSyncPdosAndHeartbeats) {
  SocketCanSettings s;
  s.protocol = CanProtocol::kCia402;
  s.bitrate = 500000;
  s.can_rate_hz = 200.0;
  s.heartbeat_period_s = 0.1;
  s.controller_heartbeat_s = 0.05;
  const BusLoad b = ComputeBusLoad(s, 4);
  EXPECT_DOUBLE_EQ(b.frames_per_s, 200 + 3 * 4 * 200 + 40 + 20);
  const double bits = 200 * WorstCaseFrameBits(0) + 800 * (2 * WorstCaseFrameBits(6) + WorstCaseFrameBits(4)) +
                      60 * WorstCaseFrameBits(1);
  EXPECT_DOUBLE_EQ(b.bits_per_s, bits);
}

}  // namespace
}  // namespace mecanumd::can
