#pragma once
// ODrive "CAN Simple": frame encoders and decoders for a velocity-controlled
// axis, for firmware 0.5.x (ODrive v3) and 0.6.x (the current DBC). Pure and
// RT-safe. ID = node_id << 5 | cmd_id; little-endian; IEEE-754 float32.
// Facts and byte examples: docs/socketcan.md and the shared CAN notes.

#include "core/drive/can/can_frame.hpp"

#include <cstdint>
#include <optional>

namespace mecanumd::can::odrive {

enum class Firmware : std::uint8_t { k05, k06 };

inline constexpr std::uint32_t kMaxNodeId = 0x3F;

enum Cmd : std::uint32_t {
  kHeartbeat = 0x01,
  kEstop = 0x02,
  kGetError = 0x03,  ///< 0.6.x; 0.5.x: Get_Motor_Error
  kSetAxisState = 0x07,
  kGetEncoderEstimates = 0x09,
  kSetControllerMode = 0x0B,
  kSetInputVel = 0x0D,
  kClearErrors = 0x18,
};

enum AxisState : std::uint32_t { kUndefined = 0, kIdle = 1, kStartup = 2, kClosedLoopControl = 8 };
enum ControlMode : std::uint32_t { kVelocityControl = 2 };
enum InputMode : std::uint32_t { kPassthrough = 1, kVelRamp = 2 };

/// Axis error bits that differ between generations (the heartbeat's u32).
[[nodiscard]] constexpr std::uint32_t WatchdogErrorBit(Firmware fw) { return fw == Firmware::k06 ? 0x01000000U : 0x800U; }
[[nodiscard]] constexpr std::uint32_t EstopErrorBit(Firmware fw) { return fw == Firmware::k06 ? 0x02000000U : 0x4000U; }

[[nodiscard]] constexpr std::uint32_t Id(std::uint32_t node_id, std::uint32_t cmd) { return (node_id << 5) | (cmd & 0x1F); }
[[nodiscard]] constexpr std::uint32_t NodeOf(std::uint32_t id) { return (id >> 5) & 0x3F; }
[[nodiscard]] constexpr std::uint32_t CmdOf(std::uint32_t id) { return id & 0x1F; }

// ---- host -> ODrive ----
[[nodiscard]] Frame SetInputVel(std::uint32_t node_id, float vel_turns_s, float torque_ff_nm = 0.0F);
[[nodiscard]] Frame SetAxisState(std::uint32_t node_id, std::uint32_t state);
[[nodiscard]] Frame SetControllerMode(std::uint32_t node_id, std::uint32_t control_mode, std::uint32_t input_mode);
/// 0.6.x: DLC 1, Identify = 0; 0.5.x: no payload.
[[nodiscard]] Frame ClearErrors(std::uint32_t node_id, Firmware fw);
[[nodiscard]] Frame Estop(std::uint32_t node_id);
/// RTR request with DLC 8 (the length of the reply).
[[nodiscard]] Frame RequestEncoderEstimates(std::uint32_t node_id);

// ---- ODrive -> host ----
struct Heartbeat {
  std::uint32_t axis_error{0};
  std::uint8_t axis_state{0};
  /// 0.6.x: Procedure_Result. 0.5.x: 0.
  std::uint8_t procedure_result{0};
  /// 0.5.x: motor / encoder / controller error flags (bytes 5.0, 6.0, 7.0).
  bool motor_error{false};
  bool encoder_error{false};
  bool controller_error{false};
  bool trajectory_done{false};
  /// Any error the host must treat as a fault.
  [[nodiscard]] bool any_error() const { return axis_error != 0 || motor_error || encoder_error || controller_error; }
};
struct EncoderEstimates {
  float pos_turns{0.0F};
  float vel_turns_s{0.0F};
};
struct ErrorReport {  // Get_Error, 0.6.x
  std::uint32_t active_errors{0};
  std::uint32_t disarm_reason{0};
};

[[nodiscard]] std::optional<Heartbeat> DecodeHeartbeat(const Frame& f, Firmware fw);
[[nodiscard]] std::optional<EncoderEstimates> DecodeEncoderEstimates(const Frame& f);
[[nodiscard]] std::optional<ErrorReport> DecodeError(const Frame& f, Firmware fw);

// ---- the ODrive's side (the simulator) ----
[[nodiscard]] Frame EncodeHeartbeat(std::uint32_t node_id, const Heartbeat& hb, Firmware fw);
[[nodiscard]] Frame EncodeEncoderEstimates(std::uint32_t node_id, const EncoderEstimates& e);
[[nodiscard]] Frame EncodeError(std::uint32_t node_id, const ErrorReport& e);

}  // namespace mecanumd::can::odrive
