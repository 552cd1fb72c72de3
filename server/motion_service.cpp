#include "server/motion_service.hpp"

#include "core/loop/control_loop.hpp"
#include "core/loop/names.hpp"
#include "core/loop/plan_submit.hpp"
#include "core/motion/planner.hpp"
#include "server/request_json.hpp"
#include "server/telemetry_json.hpp"

#include <chrono>
#include <cmath>
#include <thread>

namespace mecanumd::server {

using nlohmann::json;
using namespace std::chrono_literals;

namespace {

constexpr double kMaxAngleRequest_rad = 1000.0;
constexpr double kMaxSpeedScaleRequest = 1000.0;  // then (0, 1] is checked with its own message
constexpr std::size_t kMaxPreviewSamples = 1000;
// A plan starts from rest: a moving robot is stopped first, for at most this long.
constexpr auto kStopWait = 3s;
constexpr auto kStopPoll = 2ms;
constexpr auto kHandledWait = 1s;
constexpr auto kHandledPoll = 200us;

struct MotionRequest {
  motion::PathRequest path;
  bool goto_keeps_heading{false};  // goto without theta_rad: keep the heading it has
  double speed_scale{1.0};
  bool is_path{false};
};

ApiError FromMotionError(const motion::MotionError& e) {
  const std::string& c = e.code();
  const int status = (c == "zero_length" || c == "waypoint_too_close" || c == "infeasible" || c == "plan_too_long") ? 422
                     : c == "invalid_state"                                                                        ? 409
                                                                                                                   : 400;
  return MakeError(status, c, e.what(), e.field().empty() ? std::nullopt : std::optional<std::string>(e.field()));
}

double ReadSpeedScale(FieldReader& reader) {
  const double k = reader.Number("speed_scale", 1.0, kMaxSpeedScaleRequest);
  try {
    motion::ValidateSpeedScale(k);
  } catch (const motion::MotionError& e) {
    throw RequestError(FromMotionError(e));
  }
  return k;
}

double RequiredNumber(FieldReader& reader, std::string_view key, double max_abs, const std::string& what) {
  if (!reader.Has(key)) {
    throw RequestError(MakeError(400, "missing_field", "Field \"" + std::string(key) + "\" is required: " + what + ".", std::string(key)));
  }
  return reader.Number(key, 0.0, max_abs);
}

MotionRequest ParseGoto(const json& body) {
  MotionRequest out;
  FieldReader reader(body);
  const double x = RequiredNumber(reader, "x_m", kMaxPositionRequest_m, "the goal's x in the world (odometry) frame, metres");
  const double y = RequiredNumber(reader, "y_m", kMaxPositionRequest_m, "the goal's y in the world (odometry) frame, metres");
  out.goto_keeps_heading = !reader.Has("theta_rad");
  const double theta = reader.Number("theta_rad", 0.0, kMaxAngleRequest_rad);
  out.speed_scale = ReadSpeedScale(reader);
  reader.Finish();
  out.path = motion::GotoRequest(x, y, theta);
  if (out.goto_keeps_heading) out.path.waypoints[0].theta_rad.reset();
  return out;
}

// Re-labels an error of one waypoint's reader with its place in the array.
RequestError InWaypoint(const RequestError& e, std::size_t i) {
  ApiError error = e.error();
  const std::string prefix = "waypoints/" + std::to_string(i);
  if (error.field) {
    const std::string quoted = "\"" + *error.field + "\"";
    const std::string full = prefix + "/" + *error.field;
    if (const auto at = error.message.find(quoted); at != std::string::npos) error.message.replace(at, quoted.size(), "\"" + full + "\"");
    error.field = full;
  } else {
    error.field = prefix;
    error.message = "Field \"" + prefix + "\": " + error.message;
  }
  return RequestError(error);
}

MotionRequest ParsePath(const json& body) {
  MotionRequest out;
  out.is_path = true;
  RequireObject(body);
  if (!body.contains("waypoints")) {
    throw RequestError(MakeError(400, "missing_field", "Field \"waypoints\" is required: an array of {\"x_m\", \"y_m\", \"theta_rad\"?}.", "waypoints"));
  }
  const json& wps = body.at("waypoints");
  json rest = body;
  rest.erase("waypoints");
  FieldReader reader(rest);
  const std::string heading = reader.Choice("heading", "path", {"path", "fixed", "waypoints"});
  out.path.heading = heading == "fixed" ? motion::HeadingMode::kFixed
                     : heading == "waypoints" ? motion::HeadingMode::kWaypoints
                                              : motion::HeadingMode::kPath;
  out.path.corner_tolerance_m = reader.Number("corner_tolerance_m", 0.05, motion::kMaxCornerTolerance_m);
  if (out.path.corner_tolerance_m < 0.0) {
    throw RequestError(MakeError(400, "out_of_range", "Field \"corner_tolerance_m\" must be >= 0 (0: stop at every corner), got " +
                                                          FormatNumber(out.path.corner_tolerance_m) + ".",
                                 "corner_tolerance_m"));
  }
  out.speed_scale = ReadSpeedScale(reader);
  reader.Finish();

  if (!wps.is_array()) {
    throw RequestError(MakeError(400, "invalid_type", "Field \"waypoints\" must be an array of objects, got " + TypeName(wps) + " " + Quote(wps) + ".", "waypoints"));
  }
  if (wps.empty()) throw RequestError(MakeError(400, "missing_field", "Field \"waypoints\" needs at least one waypoint.", "waypoints"));
  if (wps.size() > motion::kMaxWaypoints) {
    throw RequestError(MakeError(400, "too_many_waypoints",
                                 "Field \"waypoints\" may hold at most " + std::to_string(motion::kMaxWaypoints) + " waypoints, got " +
                                     std::to_string(wps.size()) + ".",
                                 "waypoints"));
  }
  for (std::size_t i = 0; i < wps.size(); ++i) {
    try {
      FieldReader w(wps[i]);
      motion::Waypoint wp;
      wp.x_m = RequiredNumber(w, "x_m", kMaxPositionRequest_m, "the waypoint's x, metres");
      wp.y_m = RequiredNumber(w, "y_m", kMaxPositionRequest_m, "the waypoint's y, metres");
      if (w.Has("theta_rad")) wp.theta_rad = w.Number("theta_rad", 0.0, kMaxAngleRequest_rad);
      w.Finish();
      out.path.waypoints.push_back(wp);
    } catch (const RequestError& e) {
      throw InWaypoint(e, i);
    }
  }
  return out;
}

std::optional<ApiError> Conflict(const ControlLoop& loop, const Telemetry& t) {
  if (loop.estop_latched() || t.estop || t.mode == Mode::kEStop) {
    return MakeError(409, "estop_latched", "The e-stop is latched; clear it with DELETE /api/v1/estop before sending motion.");
  }
  if (t.mode == Mode::kFault) {
    return MakeError(409, "fault_active", "A drive fault is active; clear it with POST /api/v1/faults/clear before sending motion.");
  }
  return std::nullopt;
}

motion::WheelLimitSet CurrentLimits(const LiveLimits& live, double scale) {
  WheelVector speed(live.wheel_count), accel(live.wheel_count);
  for (std::size_t i = 0; i < live.wheel_count; ++i) {
    speed[static_cast<Eigen::Index>(i)] = live.max_wheel_speed_rad_s[i];
    accel[static_cast<Eigen::Index>(i)] = live.max_accel_rad_s2[i];
  }
  return motion::ScaledLimits(speed, accel, scale);
}

json PoseJson(const Pose2d& p) { return {{"x", p.x_m}, {"y", p.y_m}, {"theta", p.theta_rad}}; }

std::string_view LimitKindName(motion::LimitKind k) {
  switch (k) {
    case motion::LimitKind::kSpeed: return "speed";
    case motion::LimitKind::kAccel: return "accel";
    case motion::LimitKind::kStop: return "stop";
    case motion::LimitKind::kNone: return "";
  }
  return "";
}

json PlanSummary(const motion::Plan& plan, const MotionRequest& request, const Pose2d& start) {
  const motion::PathPoint end = plan.path.Eval(plan.path.length());
  return {{"kind", request.is_path ? "path" : "goto"},
          {"duration_s", plan.duration_s()},
          {"path_length", plan.path.length()},
          {"speed_scale", request.speed_scale},
          {"limit_fraction", request.speed_scale * kTrackingHeadroom},
          {"start", PoseJson(start)},
          {"goal", {{"x", end.q[1]}, {"y", end.q[2]}, {"theta", end.q[0]}}}};
}

}  // namespace

MotionService::MotionService(ControlLoop& loop, ConfigStore& config) : loop_(loop), config_(config) {}

std::variant<json, ApiError> MotionService::Goto(const json& body, SourceId source, bool wait_for_rest) {
  return Execute(body, false, source, wait_for_rest);
}

std::variant<json, ApiError> MotionService::Path(const json& body, SourceId source, bool wait_for_rest) {
  return Execute(body, true, source, wait_for_rest);
}

std::variant<json, ApiError> MotionService::Execute(const json& body, bool is_path, SourceId source, bool wait_for_rest) {
  MotionRequest request;
  try {
    request = is_path ? ParsePath(body) : ParseGoto(body);
  } catch (const RequestError& e) {
    return e.error();
  }
  std::lock_guard lock(plan_mutex_);
  Telemetry t = loop_.ReadTelemetry();
  if (auto conflict = Conflict(loop_, t)) return *conflict;
  if ((t.mode == Mode::kMoving || t.mode == Mode::kStopping) && !wait_for_rest) {
    return MakeError(409, "not_at_rest",
                     "A plan starts from rest and the robot is moving; send \"stop\" first and wait for mode \"idle\" "
                     "(POST /api/v1/cmd/goto and /api/v1/cmd/path do this themselves).");
  }
  if (t.mode == Mode::kMoving || t.mode == Mode::kStopping) {
    // A plan starts from rest: stop what runs (a plan or a twist) and plan
    // from where the robot comes to rest.
    Command stop;
    stop.kind = CommandKind::kStop;
    stop.source = source;
    if (!loop_.TrySubmit(stop)) {
      return MakeError(503, "queue_full", "The control loop's command queue is full; the command was not accepted. Retry shortly.");
    }
    const std::uint64_t after = t.seq + 2;
    const auto deadline = std::chrono::steady_clock::now() + kStopWait;
    while (std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(kStopPoll);
      t = loop_.ReadTelemetry();
      if (t.seq >= after && t.mode != Mode::kMoving && t.mode != Mode::kStopping) break;
    }
    if (auto conflict = Conflict(loop_, t)) return *conflict;
    if (t.mode == Mode::kMoving || t.mode == Mode::kStopping) {
      return MakeError(409, "not_at_rest", "The robot did not come to rest within 3 s (another client keeps commanding motion?); the plan was not started.");
    }
  }
  if (request.goto_keeps_heading) request.path.waypoints[0].theta_rad = t.pose.theta_rad;
  try {
    const auto kinematics = config_.kinematics();
    const motion::Plan plan = motion::MakePlan(*kinematics, CurrentLimits(config_.live_limits(), request.speed_scale * kTrackingHeadroom),
                                               t.pose, request.path);
    const SubmitPlanResult submitted = SubmitPlan(loop_, plan, is_path ? PlanKind::kPath : PlanKind::kGoto, source);
    if (submitted.status == SubmitPlanStatus::kQueueFull) {
      return MakeError(503, "queue_full", "The control loop's command queue is full; the command was not accepted. Retry shortly.");
    }
    if (submitted.status == SubmitPlanStatus::kNoSlot) {
      return MakeError(503, "no_trajectory_slot", "Every trajectory slot is still in use by the loop; retry shortly.");
    }
    // Answer with what the loop did, not with what we hope it will do: wait
    // (a few cycles) until it has handled this plan, so that "accepted" means
    // running and a twist sent right after the reply meets the running plan.
    const auto handled_by = std::chrono::steady_clock::now() + kHandledWait;
    t = loop_.ReadTelemetry();
    while (t.plan_received_id < submitted.plan_id && std::chrono::steady_clock::now() < handled_by) {
      std::this_thread::sleep_for(kHandledPoll);
      t = loop_.ReadTelemetry();
    }
    if (t.plan_received_id < submitted.plan_id) {
      // The loop is not cycling; it must not start this plan later, unasked.
      Command cancel;
      cancel.kind = CommandKind::kStop;
      cancel.source = source;
      (void)loop_.TrySubmit(cancel);
      return MakeError(503, "loop_not_responding",
                       "The control loop did not take the plan within 1 s; it was cancelled. Check GET /api/v1/state.");
    }
    if (t.plan.id != submitted.plan_id) {
      // Refused by the loop (an e-stop or a fault arrived on the way).
      if (auto conflict = Conflict(loop_, t)) return *conflict;
      return MakeError(409, "plan_refused", "The control loop refused the plan (shutting down?); see GET /api/v1/state.");
    }
    json reply = PlanSummary(plan, request, t.pose);
    reply["accepted"] = true;
    reply["plan_id"] = submitted.plan_id;
    return reply;
  } catch (const motion::MotionError& e) {
    return FromMotionError(e);
  }
}

std::variant<json, ApiError> MotionService::Preview(const json& body) {
  MotionRequest request;
  try {
    RequireObject(body);
    request = body.contains("waypoints") ? ParsePath(body) : ParseGoto(body);
  } catch (const RequestError& e) {
    return e.error();
  }
  const Telemetry t = loop_.ReadTelemetry();
  if (request.goto_keeps_heading) request.path.waypoints[0].theta_rad = t.pose.theta_rad;
  try {
    const auto kinematics = config_.kinematics();
    const motion::Plan plan = motion::MakePlan(*kinematics, CurrentLimits(config_.live_limits(), request.speed_scale * kTrackingHeadroom),
                                               t.pose, request.path);
    json reply = PlanSummary(plan, request, t.pose);
    const motion::SpeedProfile& prof = plan.profile;
    const std::size_t n = prof.s.size();
    const std::size_t stride = (n + kMaxPreviewSamples - 1) / kMaxPreviewSamples;
    json samples = json::array();
    for (std::size_t k = 0; k < n; k += stride) {
      const std::size_t i = (k + stride >= n) ? n - 1 : k;
      const motion::PathPoint p = plan.path.Eval(prof.s[i]);
      const double sdot = std::sqrt(std::max(0.0, prof.x[i]));
      const std::string_view limit = LimitKindName(prof.limiting_kind[i]);
      const std::int8_t wheel = prof.limiting_wheel[i];
      samples.push_back({{"t_s", prof.t_s[i]},
                         {"s", prof.s[i]},
                         {"pose", {{"x", p.q[1]}, {"y", p.q[2]}, {"theta", p.q[0]}}},
                         {"twist_world", {{"vx", p.dq[1] * sdot}, {"vy", p.dq[2] * sdot}, {"wz", p.dq[0] * sdot}}},
                         {"limit", limit.empty() ? json(nullptr) : json(std::string(limit))},
                         {"limiting_wheel", wheel >= 0 ? json(kinematics->wheels()[static_cast<std::size_t>(wheel)].name) : json(nullptr)},
                         {"limit_ratio", prof.limit_ratio[i]}});
      if (i == n - 1) break;
    }
    reply["waypoint_s"] = plan.path.waypoint_s();
    reply["samples"] = std::move(samples);
    return reply;
  } catch (const motion::MotionError& e) {
    return FromMotionError(e);
  }
}

json MotionService::State() const {
  const Telemetry t = loop_.ReadTelemetry();
  return {{"plan", PlanToJson(t)}, {"pose", PoseJson(t.pose)}, {"mode", ModeName(t.mode)}};
}

}  // namespace mecanumd::server
