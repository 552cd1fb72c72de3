#pragma once
// Host side of one ODrive axis (CAN Simple), velocity control.
//   configure: wait for a heartbeat, Set_Controller_Mode(VELOCITY, input mode), Clear_Errors
//   enable:    Set_Axis_State(CLOSED_LOOP_CONTROL); done at the first later heartbeat with
//              state 8 and no error; a heartbeat with an error refuses
//   each cycle: Set_Input_Vel (this also feeds the ODrive's axis watchdog),
//              optionally an RTR Get_Encoder_Estimates
//   disable:   Set_Input_Vel 0 then Set_Axis_State(IDLE); done at a heartbeat in IDLE
//   reset:     Clear_Errors, then the enable sequence

#include "core/drive/can/can_node.hpp"
#include "core/drive/can/odrive_protocol.hpp"

namespace mecanumd::can {

struct OdriveNodeSettings {
  odrive::Firmware firmware{odrive::Firmware::k06};
  std::uint32_t input_mode{odrive::kPassthrough};
  bool request_encoder_estimates{false};  ///< RTR each cycle instead of the ODrive's cyclic message
};

class OdriveNode final : public CanNode {
 public:
  OdriveNode(std::uint8_t node_id, const WheelScale& scale, const NodeTiming& timing, const OdriveNodeSettings& settings)
      : CanNode(node_id, scale, timing), settings_(settings) {}

  void OnFrame(const Frame& f, double now_s) override;
  [[nodiscard]] std::uint32_t reported_state() const override { return axis_state_; }
  [[nodiscard]] const char* reported_state_name() const override;
  [[nodiscard]] std::uint32_t axis_error() const { return axis_error_; }

 protected:
  void TickPhase(double now_s, double command_rad_s, NodeFrames& out) override;
  void OnBeginConfigure(double now_s) override;
  void OnBeginEnable(double now_s) override;
  void OnBeginDisable(double now_s) override;
  void OnBeginReset(double now_s) override;

 private:
  OdriveNodeSettings settings_;
  std::uint8_t axis_state_{odrive::kUndefined};
  std::uint32_t axis_error_{0};
  bool sent_setup_{false};
  bool sent_request_{false};
  bool clear_first_{false};
  double request_s_{0.0};  // when the state request went out
  bool have_position_{false};
  float last_pos_turns_{0.0F};
};

}  // namespace mecanumd::can
