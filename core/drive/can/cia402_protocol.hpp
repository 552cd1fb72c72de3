#pragma once
// CANopen (CiA 301) frames and the CiA 402 drive state machine, for a wheel in
// profile velocity mode. Pure and RT-safe. Little-endian everywhere.
//
// PDO mapping the backend configures by SDO at start-up ("lean"):
//   RPDO1 (0x200+n, 6 bytes): controlword 0x6040 (u16), target velocity 0x60FF (i32)
//   TPDO1 (0x180+n, 6 bytes): statusword 0x6041 (u16), velocity actual 0x606C (i32)
//   TPDO2 (0x280+n, 4 bytes): position actual 0x6064 (i32)
// all synchronous (transmission type 1): the host sends SYNC each CAN cycle.

#include "core/drive/can/can_frame.hpp"

#include <cstdint>
#include <optional>

namespace mecanumd::can::cia402 {

inline constexpr std::uint32_t kMaxNodeId = 127;

// COB-ID bases (CiA 301 predefined connection set).
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;
inline constexpr std::uint32_t kTpdo1Base = 0x180;
inline constexpr std::uint32_t kRpdo1Base = 0x200;
inline constexpr std::uint32_t kTpdo2Base = 0x280;
inline constexpr std::uint32_t kSdoTxBase = 0x580;  ///< server (drive) -> client
inline constexpr std::uint32_t kSdoRxBase = 0x600;  ///< client -> server (drive)
inline constexpr std::uint32_t kHeartbeatBase = 0x700;

enum class NmtCommand : std::uint8_t {
  kStart = 1,
  kStop = 2,
  kEnterPreOperational = 128,
  kResetNode = 129,
  kResetCommunication = 130,
};

enum class NmtState : std::uint8_t { kBootUp = 0, kStopped = 4, kOperational = 5, kPreOperational = 127 };

// Controlword commands (typical values).
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;
inline constexpr std::uint16_t kCwHalt = 0x0100;

/// The drive's state, decoded from the statusword (masks from ros2_canopen state.cpp).
enum class State402 : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,
};
[[nodiscard]] State402 DecodeStatusword(std::uint16_t statusword);
[[nodiscard]] const char* State402Name(State402 s);
/// The statusword a drive in state `s` reports (the simulator's side; bit 9 "remote" set).
[[nodiscard]] std::uint16_t StatuswordFor(State402 s);

/// The controlword that moves a drive one step towards operation enabled from
/// `s`; in kFault the caller alternates kCwDisableVoltage and kCwFaultReset
/// for the rising edge of bit 7.
[[nodiscard]] std::uint16_t NextControlwordForEnabling(State402 s);

// ---- host -> drive ----
[[nodiscard]] Frame Nmt(NmtCommand command, std::uint8_t node_id);  ///< node 0 = all nodes
[[nodiscard]] Frame Sync();
/// Expedited SDO download (write) of 1, 2 or 4 bytes.
[[nodiscard]] Frame SdoWrite(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                             std::uint8_t size_bytes);
[[nodiscard]] Frame Rpdo1(std::uint8_t node_id, std::uint16_t controlword, std::int32_t target_velocity);
/// The host's own heartbeat (it is the producer the drives' consumers watch).
[[nodiscard]] Frame HeartbeatFrame(std::uint8_t node_id, NmtState state);

// ---- drive -> host ----
struct SdoReply {
  std::uint16_t index{0};
  std::uint8_t subindex{0};
  bool ok{false};              ///< 0x60 download confirmed; false: 0x80 abort
  std::uint32_t abort_code{0};
};
struct Tpdo1 {
  std::uint16_t statusword{0};
  std::int32_t velocity{0};  ///< 0x606C, device units
};
struct Emcy {
  std::uint16_t error_code{0};  ///< 0 = error reset / no error
  std::uint8_t error_register{0};
};

[[nodiscard]] std::optional<SdoReply> DecodeSdoReply(const Frame& f, std::uint8_t node_id);
[[nodiscard]] std::optional<Tpdo1> DecodeTpdo1(const Frame& f, std::uint8_t node_id);
[[nodiscard]] std::optional<std::int32_t> DecodeTpdo2(const Frame& f, std::uint8_t node_id);
[[nodiscard]] std::optional<NmtState> DecodeHeartbeat(const Frame& f, std::uint8_t node_id);
[[nodiscard]] std::optional<Emcy> DecodeEmcy(const Frame& f, std::uint8_t node_id);

// ---- the drive's side (the simulator) ----
struct SdoWriteRequest {
  std::uint16_t index{0};
  std::uint8_t subindex{0};
  std::uint32_t value{0};
  std::uint8_t size_bytes{0};
};
[[nodiscard]] std::optional<SdoWriteRequest> DecodeSdoWrite(const Frame& f, std::uint8_t node_id);
[[nodiscard]] Frame SdoAck(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex);
[[nodiscard]] Frame SdoAbort(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t code);
[[nodiscard]] Frame EncodeTpdo1(std::uint8_t node_id, const Tpdo1& t);
[[nodiscard]] Frame EncodeTpdo2(std::uint8_t node_id, std::int32_t position);
[[nodiscard]] Frame EncodeEmcy(std::uint8_t node_id, const Emcy& e);

// EMCY codes the backend and simulator name.
inline constexpr std::uint16_t kEmcyHeartbeatError = 0x8130;
inline constexpr std::uint16_t kEmcyOutputCurrent = 0x2300;
// SDO abort: object does not exist.
inline constexpr std::uint32_t kSdoAbortNoObject = 0x06020000;

}  // namespace mecanumd::can::cia402
