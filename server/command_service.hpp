#pragma once
// The one command path of the edge: REST handlers and WebSocket clients both
// call these, so validation, saturation preview and the watchdog are the same
// for every source. Thread-safe; never blocks the loop (submits through
// ControlLoop::TrySubmit).

#include "core/loop/command.hpp"
#include "server/api_error.hpp"
#include "server/config_store.hpp"
#include "server/motion_service.hpp"

#include <nlohmann/json.hpp>

#include <variant>

namespace mecanumd {
class ControlLoop;
}

namespace mecanumd::server {

/// Reply to an accepted motion command: the wheel speeds and twist the loop
/// will aim for after saturation (the accel ramp then leads there).
struct MotionReply {
  WheelVector wheel_speed_rad_s;
  double scale{1.0};
  BodyTwist twist;  ///< body twist after saturation
  [[nodiscard]] nlohmann::json ToJson() const;  ///< {"accepted":true,"wheel_speeds_rad_s","scale","twist"}
};

template <typename T>
using Result = std::variant<T, ApiError>;

struct Ok {};

/// POST /api/v1/faults/clear: accepted, and whether the drive is still
/// resetting (real drives confirm by their next heartbeat; the state's
/// fault_reset_pending says when it is done).
struct FaultClearReply {
  bool reset_pending{false};
};

class CommandService {
 public:
  CommandService(ControlLoop& loop, ConfigStore& config);

  /// body: {"vx","vy","wz","frame","preempt"} (REST) — for the WebSocket pass the message
  /// with "type" and "id" removed. Unknown fields, non-numbers, non-finite
  /// values and a bad frame are 400; e-stop or fault is 409; a running plan
  /// is 409 plan_active unless "preempt": true; a full queue 503.
  [[nodiscard]] Result<MotionReply> Twist(const nlohmann::json& body, SourceId source);
  /// body: {"wheel_speeds_rad_s":[...],"preempt"?} with exactly one entry per wheel.
  [[nodiscard]] Result<MotionReply> Wheels(const nlohmann::json& body, SourceId source);
  [[nodiscard]] Result<Ok> Stop(SourceId source);
  [[nodiscard]] Result<Ok> EStop(SourceId source);
  [[nodiscard]] Result<Ok> EStopClear(SourceId source);
  /// Waits (off the loop, up to ~200 ms) for the loop to process the clear;
  /// 409 if a fault persists.
  [[nodiscard]] Result<FaultClearReply> FaultsClear(SourceId source);
  /// body: optional {"x","y","theta"} (null or {} resets to zero).
  [[nodiscard]] Result<Ok> OdometryReset(const nlohmann::json& body, SourceId source);
  /// Sends kCommanderLost for `source` (WebSocket disconnect).
  void ReleaseCommander(SourceId source);
  /// Planned motion (goto, path, plan preview, motion state).
  [[nodiscard]] MotionService& motion() { return motion_; }

 private:
  ControlLoop& loop_;
  ConfigStore& config_;
  MotionService motion_;
};

}  // namespace mecanumd::server
