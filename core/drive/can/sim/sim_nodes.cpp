#include "core/drive/can/sim/sim_nodes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mecanumd::can::sim {

void SimNode::Move(double target_turns_s, double now_s) {
  const double dt = last_step_s_ < 0.0 ? 0.0 : std::max(0.0, now_s - last_step_s_);
  last_step_s_ = now_s;
  const double max_step = accel_turns_s2 * dt;
  vel_turns_s_ += std::clamp(target_turns_s - vel_turns_s_, -max_step, max_step);
  pos_turns_ += vel_turns_s_ * dt;
}

// ---------------------------------------------------------------- ODrive

void SimOdrive::SendHeartbeat(Outbox& out) {
  odrive::Heartbeat hb;
  hb.axis_error = axis_error_;
  hb.axis_state = axis_state_;
  hb.procedure_result = procedure_result_;
  hb.trajectory_done = true;
  Send(out, odrive::EncodeHeartbeat(node_id_, hb, settings_.firmware));
}

void SimOdrive::OnFrame(const Frame& f, double now_s, Outbox& out) {
  if ((f.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) != 0 || odrive::NodeOf(StandardId(f)) != node_id_) return;
  // The firmware feeds the axis watchdog on every message addressed to the axis.
  last_fed_s_ = now_s;
  const std::uint32_t cmd = odrive::CmdOf(StandardId(f));
  if (IsRtr(f)) {
    if (cmd == odrive::kGetEncoderEstimates) {
      Send(out, odrive::EncodeEncoderEstimates(node_id_, {static_cast<float>(pos_turns_), static_cast<float>(vel_turns_s_)}));
    }
    return;
  }
  switch (cmd) {
    case odrive::kSetAxisState: {
      if (f.len < 4) return;
      const std::uint32_t requested = GetU32(f, 0);
      if (requested == odrive::kClosedLoopControl) {
        if (faults.refuse_enable_error != 0) {
          axis_error_ |= faults.refuse_enable_error;
          procedure_result_ = 3;  // DISARMED
          axis_state_ = odrive::kIdle;
        } else if (axis_error_ == 0) {
          closed_loop_at_s_ = now_s + faults.enable_delay_s;
          if (faults.enable_delay_s > 0.0) axis_state_ = 3;  // calibrating first
        }
      } else if (requested == odrive::kIdle) {
        axis_state_ = odrive::kIdle;
        closed_loop_at_s_ = -1.0;
        input_vel_turns_s_ = 0.0;
      }
      return;
    }
    case odrive::kSetControllerMode:
      if (f.len < 8) return;
      control_mode_ = GetU32(f, 0);
      input_mode_ = GetU32(f, 4);
      return;
    case odrive::kSetInputVel:
      if (f.len < 8) return;
      input_vel_turns_s_ = GetF32(f, 0);
      return;
    case odrive::kClearErrors:
      axis_error_ = 0;
      procedure_result_ = 0;
      watchdog_tripped = false;
      return;
    case odrive::kEstop:
      axis_error_ |= odrive::EstopErrorBit(settings_.firmware);
      axis_state_ = odrive::kIdle;
      closed_loop_at_s_ = -1.0;
      return;
    default: return;
  }
}

void SimOdrive::RaiseError(std::uint32_t code, double, Outbox&) {
  axis_error_ |= code;
  axis_state_ = odrive::kIdle;
  closed_loop_at_s_ = -1.0;
}

void SimOdrive::Step(double now_s, Outbox& out) {
  if (closed_loop_at_s_ >= 0.0 && now_s >= closed_loop_at_s_) {
    closed_loop_at_s_ = -1.0;
    axis_state_ = odrive::kClosedLoopControl;
    last_fed_s_ = now_s;
  }
  if (settings_.watchdog_timeout_s > 0.0 && !faults.watchdog_off && axis_state_ == odrive::kClosedLoopControl &&
      now_s - last_fed_s_ > settings_.watchdog_timeout_s) {
    axis_error_ |= odrive::WatchdogErrorBit(settings_.firmware);
    axis_state_ = odrive::kIdle;
    watchdog_tripped = true;
  }
  const bool closed_loop = axis_state_ == odrive::kClosedLoopControl && control_mode_ == odrive::kVelocityControl;
  // IDLE: the real axis coasts; the simulator brakes at its acceleration ceiling.
  Move(closed_loop ? input_vel_turns_s_ : 0.0, now_s);
  if (now_s >= next_heartbeat_s_) {
    next_heartbeat_s_ = now_s + settings_.heartbeat_period_s;
    if (!faults.heartbeat_stopped) SendHeartbeat(out);
  }
  if (settings_.encoder_period_s > 0.0 && now_s >= next_encoder_s_) {
    next_encoder_s_ += settings_.encoder_period_s;
    if (next_encoder_s_ < now_s) next_encoder_s_ = now_s + settings_.encoder_period_s;
    if (!faults.feedback_stopped) {
      const float vel = faults.impossible_feedback ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(vel_turns_s_);
      Send(out, odrive::EncodeEncoderEstimates(node_id_, {static_cast<float>(pos_turns_), vel}));
    }
  }
}

// ---------------------------------------------------------------- CiA 402

SimCia402::SimCia402(std::uint8_t node_id, const SimCia402Settings& settings) : SimNode(node_id), settings_(settings) {}

std::uint32_t SimCia402::Object(std::uint16_t index, std::uint8_t sub) const {
  const auto it = objects_.find((static_cast<std::uint32_t>(index) << 8) | sub);
  return it == objects_.end() ? 0 : it->second;
}

double SimCia402::HeartbeatPeriodS() const {
  const auto it = objects_.find(0x101700);
  return it == objects_.end() ? settings_.heartbeat_period_s : static_cast<double>(it->second) * 1e-3;
}

bool SimCia402::PdosMapped() const {
  // The lean mapping the backend writes; anything else: no PDOs (the test sees it).
  const std::uint32_t n = node_id_;
  return Object(0x1400, 1) == cia402::kRpdo1Base + n && Object(0x1600, 0) == 2 && Object(0x1600, 1) == 0x60400010 &&
         Object(0x1600, 2) == 0x60FF0020 && Object(0x1800, 1) == cia402::kTpdo1Base + n && Object(0x1A00, 0) == 2 &&
         Object(0x1A00, 1) == 0x60410010 && Object(0x1A00, 2) == 0x606C0020 &&
         Object(0x1801, 1) == cia402::kTpdo2Base + n && Object(0x1A01, 0) == 1 && Object(0x1A01, 1) == 0x60640020;
}

void SimCia402::ApplyControlword(std::uint16_t cw, double now_s) {
  using cia402::State402;
  controlword_ = cw;
  const bool fault_reset_edge = (cw & 0x80) != 0 && (pending_cw_prev_ & 0x80) == 0;
  pending_cw_prev_ = cw;
  if (state_ == State402::kFault) {
    if (fault_reset_edge) state_ = State402::kSwitchOnDisabled;
    return;
  }
  if (state_ == State402::kQuickStopActive) {
    if ((cw & 0x02) == 0) state_ = State402::kSwitchOnDisabled;
    return;
  }
  if ((cw & 0x02) == 0) {  // disable voltage
    state_ = State402::kSwitchOnDisabled;
    enable_at_s_ = -1.0;
    return;
  }
  if ((cw & 0x06) == 0x02) {  // quick stop
    state_ = state_ == State402::kOperationEnabled ? State402::kQuickStopActive : State402::kSwitchOnDisabled;
    return;
  }
  const bool shutdown = (cw & 0x0F) == 0x06 || (cw & 0x0F) == 0x0E;
  const bool switch_on = (cw & 0x0F) == 0x07;
  const bool enable = (cw & 0x0F) == 0x0F;
  switch (state_) {
    case State402::kSwitchOnDisabled:
      if (shutdown && faults.refuse_enable_error == 0) state_ = State402::kReadyToSwitchOn;
      break;
    case State402::kReadyToSwitchOn:
      if (switch_on) state_ = State402::kSwitchedOn;
      break;
    case State402::kSwitchedOn:
      if (shutdown) state_ = State402::kReadyToSwitchOn;
      if (enable) {
        if (enable_at_s_ < 0.0) enable_at_s_ = now_s + faults.enable_delay_s;
        if (now_s >= enable_at_s_) {
          state_ = State402::kOperationEnabled;
          enable_at_s_ = -1.0;
        }
      }
      break;
    case State402::kOperationEnabled:
      if (shutdown) state_ = State402::kReadyToSwitchOn;
      if (switch_on) state_ = State402::kSwitchedOn;
      break;
    default: break;
  }
}

void SimCia402::OnSync(double now_s, Outbox& out) {
  if (nmt_ != cia402::NmtState::kOperational || !PdosMapped()) return;
  // Synchronous RPDOs take effect at the SYNC after they arrived.
  if (rpdo_pending_) {
    rpdo_pending_ = false;
    target_units_ = pending_target_;
    ApplyControlword(pending_cw_, now_s);
  } else if (enable_at_s_ >= 0.0) {
    ApplyControlword(controlword_, now_s);  // a slow enable completes on a later SYNC
  }
  if (faults.feedback_stopped) return;
  const double vel_units = vel_turns_s_ * settings_.velocity_units_per_turn_s;
  cia402::Tpdo1 t;
  t.statusword = cia402::StatuswordFor(state_);
  t.velocity = faults.impossible_feedback ? std::numeric_limits<std::int32_t>::max()
                                          : static_cast<std::int32_t>(std::lround(vel_units));
  Send(out, cia402::EncodeTpdo1(node_id_, t));
  const double counts = std::fmod(pos_turns_ * settings_.counts_per_turn, 4294967296.0);
  const auto wrapped = static_cast<std::uint32_t>(static_cast<std::int64_t>(std::floor(counts)) & 0xFFFFFFFFLL);
  Send(out, cia402::EncodeTpdo2(node_id_, static_cast<std::int32_t>(wrapped)));
}

void SimCia402::OnFrame(const Frame& f, double now_s, Outbox& out) {
  if (!IsStandardData(f)) return;
  const std::uint32_t id = StandardId(f);
  if (id == cia402::kNmtId && f.len >= 2 && (f.data[1] == 0 || f.data[1] == node_id_)) {
    switch (static_cast<cia402::NmtCommand>(f.data[0])) {
      case cia402::NmtCommand::kStart: nmt_ = cia402::NmtState::kOperational; break;
      case cia402::NmtCommand::kStop: nmt_ = cia402::NmtState::kStopped; break;
      case cia402::NmtCommand::kEnterPreOperational: nmt_ = cia402::NmtState::kPreOperational; break;
      case cia402::NmtCommand::kResetNode:
      case cia402::NmtCommand::kResetCommunication:
        nmt_ = cia402::NmtState::kPreOperational;
        booted_ = false;
        break;
    }
    return;
  }
  if (id == cia402::kSyncId) return OnSync(now_s, out);
  const std::uint32_t consumer = Object(0x1016, 1);
  if (consumer != 0 && id == cia402::kHeartbeatBase + ((consumer >> 16) & 0x7F)) {
    consumer_last_s_ = now_s;  // monitoring starts with the first heartbeat
    return;
  }
  if (const auto w = cia402::DecodeSdoWrite(f, node_id_)) {
    const std::uint16_t i = w->index;
    const bool known = i == 0x6060 || i == 0x1017 || i == 0x1016 || i == 0x6007 || i == 0x1400 || i == 0x1600 ||
                       i == 0x1800 || i == 0x1801 || i == 0x1A00 || i == 0x1A01;
    if (!known || i == faults.reject_sdo_index) {
      Send(out, cia402::SdoAbort(node_id_, w->index, w->subindex, cia402::kSdoAbortNoObject));
      return;
    }
    objects_[(static_cast<std::uint32_t>(i) << 8) | w->subindex] = w->value;
    Send(out, cia402::SdoAck(node_id_, w->index, w->subindex));
    return;
  }
  if (id == cia402::kRpdo1Base + node_id_ && f.len >= 6 && nmt_ == cia402::NmtState::kOperational && PdosMapped()) {
    pending_cw_ = GetU16(f, 0);
    pending_target_ = GetI32(f, 2);
    rpdo_pending_ = true;
  }
}

void SimCia402::Reboot() {
  objects_.clear();
  nmt_ = cia402::NmtState::kPreOperational;
  state_ = cia402::State402::kSwitchOnDisabled;
  rpdo_pending_ = false;
  controlword_ = 0;
  pending_cw_prev_ = 0;
  target_units_ = 0;
  enable_at_s_ = -1.0;
  consumer_last_s_ = -1.0;
  vel_turns_s_ = 0.0;
  booted_ = false;
}

void SimCia402::SendEmcy(std::uint16_t code, Outbox& out) { Send(out, cia402::EncodeEmcy(node_id_, {code, 0x01})); }

void SimCia402::RaiseError(std::uint32_t code, double, Outbox& out) {
  state_ = cia402::State402::kFault;
  SendEmcy(static_cast<std::uint16_t>(code), out);
}

void SimCia402::Step(double now_s, Outbox& out) {
  if (!booted_) {
    booted_ = true;
    ++boots_;
    Send(out, cia402::HeartbeatFrame(node_id_, cia402::NmtState::kBootUp));
    next_heartbeat_s_ = now_s;
  }
  // Heartbeat consumer: the controller went silent -> EMCY 0x8130, then the
  // abort connection option (0x6007 = 3: quick stop).
  const std::uint32_t consumer = Object(0x1016, 1);
  const double timeout_s = static_cast<double>(consumer & 0xFFFF) * 1e-3;
  if (consumer != 0 && timeout_s > 0.0 && !faults.watchdog_off && consumer_last_s_ >= 0.0 && now_s - consumer_last_s_ > timeout_s) {
    consumer_last_s_ = -1.0;  // one EMCY per loss; monitoring restarts with the next heartbeat
    Send(out, cia402::EncodeEmcy(node_id_, {cia402::kEmcyHeartbeatError, 0x11}));
    if (state_ == cia402::State402::kOperationEnabled) {
      state_ = Object(0x6007, 0) == 3 ? cia402::State402::kQuickStopActive : cia402::State402::kFault;
    }
    watchdog_tripped = true;
  }
  double target = 0.0;
  if (state_ == cia402::State402::kOperationEnabled) {
    target = static_cast<double>(target_units_) / settings_.velocity_units_per_turn_s;
  }
  Move(target, now_s);
  if (state_ == cia402::State402::kQuickStopActive && vel_turns_s_ == 0.0) state_ = cia402::State402::kSwitchOnDisabled;
  const double period = HeartbeatPeriodS();
  if (period > 0.0 && now_s >= next_heartbeat_s_) {
    next_heartbeat_s_ = now_s + period;
    if (!faults.heartbeat_stopped) Send(out, cia402::HeartbeatFrame(node_id_, nmt_));
  }
}

}  // namespace mecanumd::can::sim
