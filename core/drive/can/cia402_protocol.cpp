#include "core/drive/can/cia402_protocol.hpp"

namespace mecanumd::can::cia402 {

State402 DecodeStatusword(std::uint16_t sw) {
  if ((sw & 0x4F) == 0x00) return State402::kNotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40) return State402::kSwitchOnDisabled;
  if ((sw & 0x6F) == 0x21) return State402::kReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23) return State402::kSwitchedOn;
  if ((sw & 0x6F) == 0x27) return State402::kOperationEnabled;
  if ((sw & 0x6F) == 0x07) return State402::kQuickStopActive;
  if ((sw & 0x4F) == 0x0F) return State402::kFaultReactionActive;
  if ((sw & 0x4F) == 0x08) return State402::kFault;
  return State402::kUnknown;
}

const char* State402Name(State402 s) {
  switch (s) {
    case State402::kNotReadyToSwitchOn: return "not_ready_to_switch_on";
    case State402::kSwitchOnDisabled: return "switch_on_disabled";
    case State402::kReadyToSwitchOn: return "ready_to_switch_on";
    case State402::kSwitchedOn: return "switched_on";
    case State402::kOperationEnabled: return "operation_enabled";
    case State402::kQuickStopActive: return "quick_stop_active";
    case State402::kFaultReactionActive: return "fault_reaction_active";
    case State402::kFault: return "fault";
    case State402::kUnknown: return "unknown";
  }
  return "unknown";
}

std::uint16_t StatuswordFor(State402 s) {
  constexpr std::uint16_t kRemote = 0x0200;
  constexpr std::uint16_t kVoltage = 0x0010;
  switch (s) {
    case State402::kNotReadyToSwitchOn: return kRemote;
    case State402::kSwitchOnDisabled: return kRemote | 0x0040 | kVoltage;
    case State402::kReadyToSwitchOn: return kRemote | 0x0021 | kVoltage;
    case State402::kSwitchedOn: return kRemote | 0x0023 | kVoltage;
    case State402::kOperationEnabled: return kRemote | 0x0027 | kVoltage;
    case State402::kQuickStopActive: return kRemote | 0x0007 | kVoltage;
    case State402::kFaultReactionActive: return kRemote | 0x000F | kVoltage;
    case State402::kFault: return kRemote | 0x0008 | kVoltage;
    case State402::kUnknown: return 0xFFFF;
  }
  return 0xFFFF;
}

std::uint16_t NextControlwordForEnabling(State402 s) {
  switch (s) {
    case State402::kSwitchOnDisabled: return kCwShutdown;
    case State402::kReadyToSwitchOn: return kCwSwitchOn;
    case State402::kSwitchedOn:
    case State402::kOperationEnabled: return kCwEnableOperation;
    case State402::kQuickStopActive: return kCwDisableVoltage;  // back through switch on disabled
    case State402::kFault: return kCwFaultReset;
    case State402::kNotReadyToSwitchOn:
    case State402::kFaultReactionActive:
    case State402::kUnknown: return kCwDisableVoltage;  // wait: the drive moves on by itself
  }
  return kCwDisableVoltage;
}

Frame Nmt(NmtCommand command, std::uint8_t node_id) {
  Frame f = MakeFrame(kNmtId, 2);
  f.data[0] = static_cast<std::uint8_t>(command);
  f.data[1] = node_id;
  return f;
}

Frame Sync() { return MakeFrame(kSyncId, 0); }

Frame SdoWrite(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
               std::uint8_t size_bytes) {
  Frame f = MakeFrame(kSdoRxBase + node_id, 8);
  const std::uint8_t n = size_bytes >= 1 && size_bytes <= 4 ? size_bytes : 4;
  // download initiate (0x20) | expedited (0x02) | size indicated (0x01) | (4 - n) unused bytes << 2
  f.data[0] = static_cast<std::uint8_t>(0x23 | ((4 - n) << 2));
  PutU16(f, 1, index);
  f.data[3] = subindex;
  PutU32(f, 4, n == 4 ? value : (value & ((1U << (8 * n)) - 1)));
  return f;
}

Frame Rpdo1(std::uint8_t node_id, std::uint16_t controlword, std::int32_t target_velocity) {
  Frame f = MakeFrame(kRpdo1Base + node_id, 6);
  PutU16(f, 0, controlword);
  PutI32(f, 2, target_velocity);
  return f;
}

Frame HeartbeatFrame(std::uint8_t node_id, NmtState state) {
  Frame f = MakeFrame(kHeartbeatBase + node_id, 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

std::optional<SdoReply> DecodeSdoReply(const Frame& f, std::uint8_t node_id) {
  if (!IsStandardData(f) || StandardId(f) != kSdoTxBase + node_id || f.len < 8) return std::nullopt;
  SdoReply r;
  r.index = GetU16(f, 1);
  r.subindex = f.data[3];
  if (f.data[0] == 0x60) {
    r.ok = true;
  } else if (f.data[0] == 0x80) {
    r.abort_code = GetU32(f, 4);
  } else {
    return std::nullopt;  // an upload reply or a segmented transfer: not ours
  }
  return r;
}

std::optional<Tpdo1> DecodeTpdo1(const Frame& f, std::uint8_t node_id) {
  if (!IsStandardData(f) || StandardId(f) != kTpdo1Base + node_id || f.len < 6) return std::nullopt;
  return Tpdo1{GetU16(f, 0), GetI32(f, 2)};
}

std::optional<std::int32_t> DecodeTpdo2(const Frame& f, std::uint8_t node_id) {
  if (!IsStandardData(f) || StandardId(f) != kTpdo2Base + node_id || f.len < 4) return std::nullopt;
  return GetI32(f, 0);
}

std::optional<NmtState> DecodeHeartbeat(const Frame& f, std::uint8_t node_id) {
  if (!IsStandardData(f) || StandardId(f) != kHeartbeatBase + node_id || f.len < 1) return std::nullopt;
  return static_cast<NmtState>(f.data[0] & 0x7F);  // bit 7 is the node-guarding toggle
}

std::optional<Emcy> DecodeEmcy(const Frame& f, std::uint8_t node_id) {
  if (node_id == 0 || !IsStandardData(f) || StandardId(f) != kEmcyBase + node_id || f.len < 3) return std::nullopt;
  return Emcy{GetU16(f, 0), f.data[2]};
}

std::optional<SdoWriteRequest> DecodeSdoWrite(const Frame& f, std::uint8_t node_id) {
  if (!IsStandardData(f) || StandardId(f) != kSdoRxBase + node_id || f.len < 8) return std::nullopt;
  const std::uint8_t cmd = f.data[0];
  if ((cmd & 0xF3) != 0x23) return std::nullopt;  // only expedited, size-indicated downloads, reserved bit 4 clear
  SdoWriteRequest r;
  r.size_bytes = static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03));
  r.index = GetU16(f, 1);
  r.subindex = f.data[3];
  r.value = GetU32(f, 4);
  return r;
}

Frame SdoAck(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex) {
  Frame f = MakeFrame(kSdoTxBase + node_id, 8);
  f.data[0] = 0x60;
  PutU16(f, 1, index);
  f.data[3] = subindex;
  return f;
}

Frame SdoAbort(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t code) {
  Frame f = MakeFrame(kSdoTxBase + node_id, 8);
  f.data[0] = 0x80;
  PutU16(f, 1, index);
  f.data[3] = subindex;
  PutU32(f, 4, code);
  return f;
}

Frame EncodeTpdo1(std::uint8_t node_id, const Tpdo1& t) {
  Frame f = MakeFrame(kTpdo1Base + node_id, 6);
  PutU16(f, 0, t.statusword);
  PutI32(f, 2, t.velocity);
  return f;
}

Frame EncodeTpdo2(std::uint8_t node_id, std::int32_t position) {
  Frame f = MakeFrame(kTpdo2Base + node_id, 4);
  PutI32(f, 0, position);
  return f;
}

Frame EncodeEmcy(std::uint8_t node_id, const Emcy& e) {
  Frame f = MakeFrame(kEmcyBase + node_id, 8);
  PutU16(f, 0, e.error_code);
  f.data[2] = e.error_register;
  return f;
}

}  // namespace mecanumd::can::cia402
