#pragma once
// Simulated drive nodes: the drives' side of the bus, for tests and for the
// mecanumd-cansim program (a real CAN interface such as vcan0). Each node
// implements its protocol's state machine, motion (a velocity ramp with an
// acceleration ceiling, integrated position), its cyclic messages, the
// drive-side watchdog (ODrive axis watchdog; CiA 402 heartbeat consumer) and
// injectable faults. Not real-time code: the simulator may allocate and lock.

#include "core/drive/can/can_frame.hpp"
#include "core/drive/can/cia402_protocol.hpp"
#include "core/drive/can/odrive_protocol.hpp"

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace mecanumd::can::sim {

using Outbox = std::vector<Frame>;

/// Faults a test (or the simulator's command line) injects into one node.
struct NodeFaults {
  bool silent{false};                 ///< sends nothing at all (cable pulled, node dead)
  bool heartbeat_stopped{false};      ///< sends everything but its heartbeat
  bool feedback_stopped{false};       ///< no encoder estimates / TPDOs
  bool impossible_feedback{false};    ///< reports a NaN velocity
  std::uint32_t refuse_enable_error{0};  ///< ODrive: axis error on a closed-loop request; CiA: stays switch-on-disabled
  double enable_delay_s{0.0};         ///< a slow enable (calibration, brake release)
  std::uint16_t reject_sdo_index{0};  ///< CiA: abort SDO writes to this index
  bool watchdog_off{false};           ///< the drive-side watchdog is not configured
};

class SimNode {
 public:
  virtual ~SimNode() = default;
  virtual void OnFrame(const Frame& f, double now_s, Outbox& out) = 0;
  /// Advances time: motion, watchdog, cyclic messages.
  virtual void Step(double now_s, Outbox& out) = 0;
  [[nodiscard]] virtual bool enabled() const = 0;  ///< closed loop / operation enabled
  /// Injects an error now (ODrive: axis error bits; CiA: fault + EMCY code).
  virtual void RaiseError(std::uint32_t code, double now_s, Outbox& out) = 0;

  [[nodiscard]] std::uint8_t node_id() const { return node_id_; }
  [[nodiscard]] double velocity_turns_s() const { return vel_turns_s_; }
  [[nodiscard]] double position_turns() const { return pos_turns_; }
  NodeFaults faults;
  /// Set by the drive-side watchdog when it stopped the node.
  bool watchdog_tripped{false};
  double accel_turns_s2{200.0};

 protected:
  explicit SimNode(std::uint8_t node_id) : node_id_(node_id) {}
  void Move(double target_turns_s, double now_s);
  void Send(Outbox& out, const Frame& f) const {
    if (!faults.silent) out.push_back(f);
  }

  std::uint8_t node_id_;
  double vel_turns_s_{0.0};
  double pos_turns_{0.0};
  double last_step_s_{-1.0};
};

struct SimOdriveSettings {
  odrive::Firmware firmware{odrive::Firmware::k06};
  double heartbeat_period_s{0.1};
  double encoder_period_s{0.01};  ///< 0: only on RTR request
  double watchdog_timeout_s{0.2}; ///< axis.config.watchdog_timeout; 0 disables the watchdog
};

class SimOdrive final : public SimNode {
 public:
  SimOdrive(std::uint8_t node_id, const SimOdriveSettings& settings) : SimNode(node_id), settings_(settings) {}
  void OnFrame(const Frame& f, double now_s, Outbox& out) override;
  void Step(double now_s, Outbox& out) override;
  [[nodiscard]] bool enabled() const override { return axis_state_ == odrive::kClosedLoopControl; }
  void RaiseError(std::uint32_t code, double now_s, Outbox& out) override;
  [[nodiscard]] std::uint32_t axis_error() const { return axis_error_; }
  [[nodiscard]] std::uint8_t axis_state() const { return axis_state_; }
  [[nodiscard]] std::uint32_t control_mode() const { return control_mode_; }
  [[nodiscard]] std::uint32_t input_mode() const { return input_mode_; }

 private:
  void SendHeartbeat(Outbox& out);
  SimOdriveSettings settings_;
  std::uint8_t axis_state_{odrive::kIdle};
  std::uint32_t axis_error_{0};
  std::uint8_t procedure_result_{0};
  std::uint32_t control_mode_{0};
  std::uint32_t input_mode_{0};
  double input_vel_turns_s_{0.0};
  double closed_loop_at_s_{-1.0};  // a pending closed-loop request completes then
  double last_fed_s_{0.0};
  double next_heartbeat_s_{0.0};
  double next_encoder_s_{0.0};
};

struct SimCia402Settings {
  double heartbeat_period_s{0.1};    ///< before 0x1017 is written
  double velocity_units_per_turn_s{1.0};
  double counts_per_turn{1.0};
};

class SimCia402 final : public SimNode {
 public:
  SimCia402(std::uint8_t node_id, const SimCia402Settings& settings);
  void OnFrame(const Frame& f, double now_s, Outbox& out) override;
  void Step(double now_s, Outbox& out) override;
  [[nodiscard]] bool enabled() const override { return state_ == cia402::State402::kOperationEnabled; }
  void RaiseError(std::uint32_t code, double now_s, Outbox& out) override;
  /// Only the EMCY frame, no state change.
  void SendEmcy(std::uint16_t code, Outbox& out);
  /// A power cycle or watchdog reset of the drive: the object dictionary
  /// goes back to its defaults (no PDO mapping, no heartbeat consumer, mode
  /// 0), the power stage is off and the motor stops; it sends its boot-up
  /// message (0x700 + id, 0x00) at the next Step and is pre-operational.
  void Reboot();
  [[nodiscard]] int boots() const { return boots_; }
  /// The statusword fault bit without an EMCY.
  void SetFaultState() { state_ = cia402::State402::kFault; }
  [[nodiscard]] cia402::State402 state() const { return state_; }
  [[nodiscard]] cia402::NmtState nmt_state() const { return nmt_; }
  /// The object dictionary entries written so far ((index << 8 | sub) -> value).
  [[nodiscard]] const std::map<std::uint32_t, std::uint32_t>& objects() const { return objects_; }
  [[nodiscard]] std::uint32_t Object(std::uint16_t index, std::uint8_t sub) const;

 private:
  void ApplyControlword(std::uint16_t cw, double now_s);
  void OnSync(double now_s, Outbox& out);
  [[nodiscard]] bool PdosMapped() const;
  [[nodiscard]] double HeartbeatPeriodS() const;

  SimCia402Settings settings_;
  cia402::NmtState nmt_{cia402::NmtState::kPreOperational};
  cia402::State402 state_{cia402::State402::kSwitchOnDisabled};
  std::map<std::uint32_t, std::uint32_t> objects_;
  bool rpdo_pending_{false};
  std::uint16_t pending_cw_{0};
  std::int32_t pending_target_{0};
  std::uint16_t controlword_{0};
  std::uint16_t pending_cw_prev_{0};  // for the fault-reset rising edge
  std::int32_t target_units_{0};
  double enable_at_s_{-1.0};
  bool booted_{false};
  int boots_{0};
  double next_heartbeat_s_{0.0};
  double consumer_last_s_{-1.0};  // last heartbeat of the consumed (controller) node
};

}  // namespace mecanumd::can::sim
