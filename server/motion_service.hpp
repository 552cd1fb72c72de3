#pragma once
// Planned motion at the edge: POST /api/v1/cmd/goto, /api/v1/cmd/path,
// /api/v1/motion/plan, GET /api/v1/motion and the same WebSocket messages.
// Parses and validates the body, plans off the loop (core/motion), and hands
// the finished trajectory to the loop through the one command path
// (SubmitPlan: a kPlan command naming a TrajectoryPool slot). Thread-safe:
// planning is serialised by one mutex (never taken by the loop).

#include "core/loop/command.hpp"
#include "core/loop/telemetry.hpp"
#include "server/api_error.hpp"
#include "server/config_store.hpp"

#include <nlohmann/json.hpp>

#include <mutex>
#include <variant>

namespace mecanumd {
class ControlLoop;
}

namespace mecanumd::server {

/// The planner plans against this fraction of every wheel limit (times the
/// request's speed_scale), leaving the rest to the feedback.
inline constexpr double kTrackingHeadroom = 0.9;

class MotionService {
 public:
  MotionService(ControlLoop& loop, ConfigStore& config);

  /// body {"x_m","y_m","theta_rad"?,"speed_scale"?}: plan from the current
  /// pose and start. 400 bad field, 422 cannot be planned, 409 e-stop/fault,
  /// 503 no slot/queue full. Reply {"accepted":true,"plan_id","duration_s",...}.
  /// A plan starts from rest: with `wait_for_rest` a moving robot is stopped
  /// first and the plan starts from where it comes to rest (REST); without
  /// (the WebSocket, whose I/O thread must not wait) it is 409 not_at_rest.
  [[nodiscard]] std::variant<nlohmann::json, ApiError> Goto(const nlohmann::json& body, SourceId source, bool wait_for_rest = true);
  /// body {"waypoints":[{"x_m","y_m","theta_rad"?}...],"heading"?,"speed_scale"?,"corner_tolerance_m"?}.
  [[nodiscard]] std::variant<nlohmann::json, ApiError> Path(const nlohmann::json& body, SourceId source, bool wait_for_rest = true);
  /// A goto body (no "waypoints") or a path body: the plan, without moving.
  [[nodiscard]] std::variant<nlohmann::json, ApiError> Preview(const nlohmann::json& body);
  /// GET /api/v1/motion: the running plan or the last one and how it ended.
  [[nodiscard]] nlohmann::json State() const;

 private:
  std::variant<nlohmann::json, ApiError> Execute(const nlohmann::json& body, bool is_path, SourceId source, bool wait_for_rest);

  ControlLoop& loop_;
  ConfigStore& config_;
  std::mutex plan_mutex_;  // one plan at a time: slots and ids reach the loop in order
};

}  // namespace mecanumd::server
