#include "core/drive/can/can_node.hpp"

#include <cmath>

namespace mecanumd::can {

const char* NodeFaultName(NodeFault f) {
  switch (f) {
    case NodeFault::kNone: return "";
    case NodeFault::kHeartbeatLost: return "heartbeat_lost";
    case NodeFault::kDriveError: return "drive_error";
    case NodeFault::kEmcy: return "emcy";
    case NodeFault::kStaleFeedback: return "stale_feedback";
    case NodeFault::kImpossibleFeedback: return "impossible_feedback";
    case NodeFault::kEnableTimeout: return "enable_timeout";
    case NodeFault::kEnableRefused: return "enable_refused";
    case NodeFault::kConfigRefused: return "config_refused";
    case NodeFault::kConfigTimeout: return "config_timeout";
    case NodeFault::kLeftOperational: return "left_operational";
    case NodeFault::kBusOff: return "bus_off";
    case NodeFault::kBusError: return "bus_error";
    case NodeFault::kTxFailed: return "tx_failed";
    case NodeFault::kRebooted: return "drive_rebooted";
  }
  return "";
}

const char* NodePhaseName(NodePhase p) {
  switch (p) {
    case NodePhase::kOff: return "off";
    case NodePhase::kConfiguring: return "configuring";
    case NodePhase::kDisabled: return "disabled";
    case NodePhase::kEnabling: return "enabling";
    case NodePhase::kEnabled: return "enabled";
    case NodePhase::kDisabling: return "disabling";
    case NodePhase::kFault: return "fault";
  }
  return "";
}

DriveFault ToDriveFault(NodeFault f) {
  switch (f) {
    case NodeFault::kNone: return DriveFault::kNone;
    case NodeFault::kHeartbeatLost:
    case NodeFault::kStaleFeedback:
    case NodeFault::kConfigTimeout:
    case NodeFault::kBusOff:
    case NodeFault::kBusError:
    case NodeFault::kTxFailed: return DriveFault::kCommTimeout;
    case NodeFault::kImpossibleFeedback: return DriveFault::kInvalidFeedback;
    case NodeFault::kDriveError:
    case NodeFault::kEmcy:
    case NodeFault::kEnableTimeout:
    case NodeFault::kEnableRefused:
    case NodeFault::kConfigRefused:
    case NodeFault::kRebooted:
    case NodeFault::kLeftOperational: return DriveFault::kDriveError;
  }
  return DriveFault::kDriveError;
}

void CanNode::Tick(double now_s, double command_rad_s, NodeFrames& out) {
  CheckTimeouts(now_s);
  // A faulted node is sent zero (never a stale command) by TickPhase.
  TickPhase(now_s, phase_ == NodePhase::kEnabled ? command_rad_s : 0.0, out);
}

void CanNode::CheckTimeouts(double now_s) {
  if (phase_ == NodePhase::kFault || phase_ == NodePhase::kOff) return;
  // Heartbeat monitoring starts with the first heartbeat (as a CiA 301 consumer does).
  const double lost_after_s = timing_.heartbeat_lost_periods * timing_.heartbeat_period_s;
  if (last_heartbeat_s_ >= 0.0 && now_s - last_heartbeat_s_ > lost_after_s) {
    ++heartbeat_timeouts_;
    Fault(NodeFault::kHeartbeatLost, now_s);
    return;
  }
  if (phase_ == NodePhase::kEnabled) {
    const double stale_after_s = timing_.stale_feedback_cycles * timing_.can_period_s;
    if (now_s - last_feedback_s_ > stale_after_s + 1e-9) Fault(NodeFault::kStaleFeedback, now_s);
  }
}

void CanNode::BeginConfigure(double now_s) {
  SetPhase(NodePhase::kConfiguring, now_s);
  OnBeginConfigure(now_s);
}

void CanNode::BeginEnable(double now_s) {
  if (phase_ == NodePhase::kFault) return;  // a fault needs BeginReset
  SetPhase(NodePhase::kEnabling, now_s);
  OnBeginEnable(now_s);
}

void CanNode::BeginDisable(double now_s) {
  SetPhase(NodePhase::kDisabling, now_s);
  OnBeginDisable(now_s);
}

void CanNode::BeginReset(double now_s) {
  if (phase_ != NodePhase::kFault) return;
  fault_ = NodeFault::kNone;
  fault_code_ = 0;
  // Heartbeat monitoring and feedback freshness restart: the node has to
  // report again (a reset completes only with a heartbeat after it).
  last_feedback_s_ = now_s;
  last_heartbeat_s_ = -1.0;
  SetPhase(NodePhase::kEnabling, now_s);
  OnBeginReset(now_s);
}

void CanNode::ForceFault(NodeFault fault, double now_s, std::uint32_t code) { Fault(fault, now_s, code); }

void CanNode::Fault(NodeFault f, double now_s, std::uint32_t code) {
  if (phase_ == NodePhase::kFault) return;  // the first reason stays
  fault_ = f;
  fault_code_ = code;
  SetPhase(NodePhase::kFault, now_s);
}

void CanNode::NoteSpeed(double wheel_rad_s, double now_s) {
  if (!std::isfinite(wheel_rad_s) || std::abs(wheel_rad_s) > timing_.impossible_speed_rad_s) {
    if (phase_ == NodePhase::kEnabled || phase_ == NodePhase::kEnabling) Fault(NodeFault::kImpossibleFeedback, now_s);
    return;  // never pass it on
  }
  speed_rad_s_ = wheel_rad_s;
  last_feedback_s_ = now_s;
  has_feedback_ = true;
}

void CanNode::NotePosition(double wheel_rad_delta, double now_s) {
  if (!std::isfinite(wheel_rad_delta)) {
    if (phase_ == NodePhase::kEnabled || phase_ == NodePhase::kEnabling) Fault(NodeFault::kImpossibleFeedback, now_s);
    return;
  }
  position_rad_ += wheel_rad_delta;
}

}  // namespace mecanumd::can
