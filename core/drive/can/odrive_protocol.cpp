#include "core/drive/can/odrive_protocol.hpp"

namespace mecanumd::can::odrive {

Frame SetInputVel(std::uint32_t node_id, float vel_turns_s, float torque_ff_nm) {
  Frame f = MakeFrame(Id(node_id, kSetInputVel), 8);
  PutF32(f, 0, vel_turns_s);
  PutF32(f, 4, torque_ff_nm);
  return f;
}

Frame SetAxisState(std::uint32_t node_id, std::uint32_t state) {
  Frame f = MakeFrame(Id(node_id, kSetAxisState), 8);
  PutU32(f, 0, state);
  return f;
}

Frame SetControllerMode(std::uint32_t node_id, std::uint32_t control_mode, std::uint32_t input_mode) {
  Frame f = MakeFrame(Id(node_id, kSetControllerMode), 8);
  PutU32(f, 0, control_mode);
  PutU32(f, 4, input_mode);
  return f;
}

Frame ClearErrors(std::uint32_t node_id, Firmware fw) {
  return MakeFrame(Id(node_id, kClearErrors), fw == Firmware::k06 ? 1 : 0);  // Identify = 0
}

Frame Estop(std::uint32_t node_id) { return MakeFrame(Id(node_id, kEstop), 0); }

Frame RequestEncoderEstimates(std::uint32_t node_id) {
  Frame f = MakeFrame(Id(node_id, kGetEncoderEstimates), 8);
  f.can_id |= CAN_RTR_FLAG;
  return f;
}

std::optional<Heartbeat> DecodeHeartbeat(const Frame& f, Firmware fw) {
  if (!IsStandardData(f) || CmdOf(StandardId(f)) != kHeartbeat || f.len < 5) return std::nullopt;
  Heartbeat hb;
  hb.axis_error = GetU32(f, 0);
  hb.axis_state = f.data[4];
  if (fw == Firmware::k06) {
    hb.procedure_result = f.len > 5 ? f.data[5] : 0;
    hb.trajectory_done = f.len > 6 && (f.data[6] & 0x01) != 0;
  } else {
    hb.motor_error = f.len > 5 && (f.data[5] & 0x01) != 0;
    hb.encoder_error = f.len > 6 && (f.data[6] & 0x01) != 0;
    hb.controller_error = f.len > 7 && (f.data[7] & 0x01) != 0;
    hb.trajectory_done = f.len > 7 && (f.data[7] & 0x80) != 0;
  }
  return hb;
}

std::optional<EncoderEstimates> DecodeEncoderEstimates(const Frame& f) {
  if (!IsStandardData(f) || CmdOf(StandardId(f)) != kGetEncoderEstimates || f.len < 8) return std::nullopt;
  return EncoderEstimates{GetF32(f, 0), GetF32(f, 4)};
}

std::optional<ErrorReport> DecodeError(const Frame& f, Firmware fw) {
  // 0.5.x has no Get_Error: 0x03 is Get_Motor_Error (u64), reported through the heartbeat flags instead.
  if (fw != Firmware::k06 || !IsStandardData(f) || CmdOf(StandardId(f)) != kGetError || f.len < 8) return std::nullopt;
  return ErrorReport{GetU32(f, 0), GetU32(f, 4)};
}

Frame EncodeHeartbeat(std::uint32_t node_id, const Heartbeat& hb, Firmware fw) {
  Frame f = MakeFrame(Id(node_id, kHeartbeat), 8);
  PutU32(f, 0, hb.axis_error);
  f.data[4] = hb.axis_state;
  if (fw == Firmware::k06) {
    f.data[5] = hb.procedure_result;
    f.data[6] = hb.trajectory_done ? 0x01 : 0x00;
  } else {
    f.data[5] = hb.motor_error ? 0x01 : 0x00;
    f.data[6] = hb.encoder_error ? 0x01 : 0x00;
    f.data[7] = static_cast<std::uint8_t>((hb.controller_error ? 0x01 : 0x00) | (hb.trajectory_done ? 0x80 : 0x00));
  }
  return f;
}

Frame EncodeEncoderEstimates(std::uint32_t node_id, const EncoderEstimates& e) {
  Frame f = MakeFrame(Id(node_id, kGetEncoderEstimates), 8);
  PutF32(f, 0, e.pos_turns);
  PutF32(f, 4, e.vel_turns_s);
  return f;
}

Frame EncodeError(std::uint32_t node_id, const ErrorReport& e) {
  Frame f = MakeFrame(Id(node_id, kGetError), 8);
  PutU32(f, 0, e.active_errors);
  PutU32(f, 4, e.disarm_reason);
  return f;
}

}  // namespace mecanumd::can::odrive
