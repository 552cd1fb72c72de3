#include "core/drive/can/odrive_node.hpp"

namespace mecanumd::can {

const char* OdriveNode::reported_state_name() const {
  switch (axis_state_) {
    case odrive::kUndefined: return "undefined";
    case odrive::kIdle: return "idle";
    case odrive::kStartup: return "startup_sequence";
    case 3: return "full_calibration";
    case 4: return "motor_calibration";
    case 7: return "encoder_offset_calibration";
    case odrive::kClosedLoopControl: return "closed_loop_control";
    default: return "other";
  }
}

void OdriveNode::OnBeginConfigure(double) { sent_setup_ = false; }

void OdriveNode::OnBeginEnable(double) {
  sent_request_ = false;
  clear_first_ = false;
}

void OdriveNode::OnBeginDisable(double) { sent_request_ = false; }

void OdriveNode::OnBeginReset(double) {
  sent_request_ = false;
  clear_first_ = true;
}

void OdriveNode::OnFrame(const Frame& f, double now_s) {
  if (!IsStandardData(f) || odrive::NodeOf(StandardId(f)) != node_id_) return;
  switch (odrive::CmdOf(StandardId(f))) {
    case odrive::kHeartbeat: {
      const auto hb = odrive::DecodeHeartbeat(f, settings_.firmware);
      if (!hb) return;
      NoteHeartbeat(now_s);
      axis_state_ = hb->axis_state;
      axis_error_ = hb->axis_error;
      // Only a heartbeat sent after our request can confirm or refuse it.
      const bool after_request = sent_request_ && now_s > request_s_;
      switch (phase()) {
        case NodePhase::kEnabling:
          if (!after_request) break;
          // An error counts as a refusal only in a heartbeat sent well after
          // the request (one sent just before it may still show the old error).
          if (hb->any_error()) {
            if (now_s - request_s_ > 0.5 * timing_.heartbeat_period_s) Fault(NodeFault::kEnableRefused, now_s, hb->axis_error);
          } else if (hb->axis_state == odrive::kClosedLoopControl) {
            SetPhase(NodePhase::kEnabled, now_s);
          }
          break;
        case NodePhase::kEnabled:
          if (hb->any_error()) {
            Fault(NodeFault::kDriveError, now_s, hb->axis_error);
          } else if (hb->axis_state != odrive::kClosedLoopControl) {
            Fault(NodeFault::kLeftOperational, now_s, hb->axis_state);
          }
          break;
        case NodePhase::kDisabling:
          if (after_request && hb->axis_state == odrive::kIdle) SetPhase(NodePhase::kDisabled, now_s);
          break;
        default: break;
      }
      return;
    }
    case odrive::kGetEncoderEstimates: {
      const auto e = odrive::DecodeEncoderEstimates(f);
      if (!e) return;
      NoteSpeed(scale_.MotorTurnsToWheelRad(e->vel_turns_s), now_s);
      if (have_position_) {
        NotePosition(scale_.MotorTurnsToWheelRad(static_cast<double>(e->pos_turns) - last_pos_turns_), now_s);
      } else {
        StartPosition(scale_.MotorTurnsToWheelRad(e->pos_turns));
      }
      last_pos_turns_ = e->pos_turns;
      have_position_ = true;
      return;
    }
    case odrive::kGetError: {
      const auto e = odrive::DecodeError(f, settings_.firmware);
      if (e && e->active_errors != 0 && (phase() == NodePhase::kEnabled || phase() == NodePhase::kEnabling)) {
        Fault(NodeFault::kDriveError, now_s, e->active_errors);
      }
      return;
    }
    default: return;
  }
}

void OdriveNode::TickPhase(double now_s, double command_rad_s, NodeFrames& out) {
  switch (phase()) {
    case NodePhase::kOff:
    case NodePhase::kDisabled: return;
    case NodePhase::kConfiguring:
      if (!sent_setup_) {
        out.Push(odrive::SetControllerMode(node_id_, odrive::kVelocityControl, settings_.input_mode));
        out.Push(odrive::ClearErrors(node_id_, settings_.firmware));
        sent_setup_ = true;
      }
      // Configured once the axis is known to be there (its heartbeat).
      if (heartbeat_seen()) SetPhase(NodePhase::kDisabled, now_s);
      return;
    case NodePhase::kEnabling:
      out.Push(odrive::SetInputVel(node_id_, 0.0F));
      if (!sent_request_) {
        if (clear_first_) out.Push(odrive::ClearErrors(node_id_, settings_.firmware));
        out.Push(odrive::SetAxisState(node_id_, odrive::kClosedLoopControl));
        sent_request_ = true;
        request_s_ = now_s;
      }
      return;
    case NodePhase::kEnabled:
      out.Push(odrive::SetInputVel(node_id_, static_cast<float>(scale_.WheelRadSToMotorTurnsS(command_rad_s))));
      if (settings_.request_encoder_estimates) out.Push(odrive::RequestEncoderEstimates(node_id_));
      return;
    case NodePhase::kDisabling:
      out.Push(odrive::SetInputVel(node_id_, 0.0F));
      if (!sent_request_) {
        out.Push(odrive::SetAxisState(node_id_, odrive::kIdle));
        sent_request_ = true;
        request_s_ = now_s;
      }
      return;
    case NodePhase::kFault:
      // Zero, so that an axis still in closed loop (stale feedback, bus error) stops.
      out.Push(odrive::SetInputVel(node_id_, 0.0F));
      return;
  }
}

}  // namespace mecanumd::can
