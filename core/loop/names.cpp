#include "core/loop/names.hpp"

namespace mecanumd {

std::string_view ModeName(Mode m) {
  switch (m) {
    case Mode::kIdle: return "idle";
    case Mode::kMoving: return "moving";
    case Mode::kStopping: return "stopping";
    case Mode::kEStop: return "estop";
    case Mode::kFault: return "fault";
  }
  return "idle";
}

std::string_view ReasonName(Reason r) {
  switch (r) {
    case Reason::kNone: return "";
    case Reason::kStopRequested: return "stop_requested";
    case Reason::kWatchdogExpired: return "watchdog_expired";
    case Reason::kEStopLatched: return "estop_latched";
    case Reason::kEStopCleared: return "estop_cleared";
    case Reason::kDriveFault: return "drive_fault";
    case Reason::kCommanderDisconnected: return "commander_disconnected";
    case Reason::kShutdown: return "shutdown";
    case Reason::kPlanCompleted: return "plan_completed";
    case Reason::kPlanTrackingError: return "plan_tracking_error";
    case Reason::kPlanNoProgress: return "plan_no_progress";
    case Reason::kPlanPreempted: return "plan_preempted";
  }
  return "";
}

std::string_view PlanStateName(PlanState s) {
  switch (s) {
    case PlanState::kNone: return "none";
    case PlanState::kRunning: return "running";
    case PlanState::kSettling: return "settling";
    case PlanState::kCompleted: return "completed";
    case PlanState::kCancelled: return "cancelled";
    case PlanState::kAborted: return "aborted";
  }
  return "none";
}

std::string_view PlanKindName(PlanKind k) { return k == PlanKind::kPath ? "path" : "goto"; }

std::string_view DriveFaultName(DriveFault f) {
  switch (f) {
    case DriveFault::kNone: return "";
    case DriveFault::kStalled: return "stalled";
    case DriveFault::kEncoderFrozen: return "encoder_frozen";
    case DriveFault::kDriveError: return "drive_error";
    case DriveFault::kCommTimeout: return "comm_timeout";
    case DriveFault::kInvalidFeedback: return "invalid_feedback";
    case DriveFault::kInvalidValue: return "invalid_value";
  }
  return "";
}

std::string_view LoopEventName(LoopEventKind k) {
  switch (k) {
    case LoopEventKind::kOverrun: return "overrun";
    case LoopEventKind::kWatchdogFired: return "watchdog_fired";
    case LoopEventKind::kDriveFault: return "drive_fault";
    case LoopEventKind::kEStopLatched: return "estop_latched";
    case LoopEventKind::kEStopCleared: return "estop_cleared";
    case LoopEventKind::kFaultCleared: return "fault_cleared";
    case LoopEventKind::kCommandRejected: return "command_rejected";
    case LoopEventKind::kCommanderLost: return "commander_lost";
    case LoopEventKind::kPlanStarted: return "plan_started";
    case LoopEventKind::kPlanEnded: return "plan_ended";
  }
  return "";
}

}  // namespace mecanumd
