#include "server/command_service.hpp"

#include "core/kinematics/odometry.hpp"
#include "core/kinematics/saturation.hpp"
#include "core/loop/control_loop.hpp"
#include "server/request_json.hpp"
#include "server/telemetry_json.hpp"

#include <chrono>
#include <thread>

namespace mecanumd::server {

using nlohmann::json;
using namespace std::chrono_literals;

namespace {

constexpr auto kFaultClearWait = 200ms;
constexpr auto kFaultClearPoll = 1ms;
// Cycles to let pass after the clear before reading the outcome: one to
// process the command, one more so the snapshot reflects it.
constexpr std::uint64_t kFaultClearCycles = 2;

ApiError QueueFull() {
  return MakeError(503, "queue_full", "The control loop's command queue is full; the command was not accepted. Retry shortly.");
}

// " (front_left: stalled, rear_left: comm_timeout)" for the faulted wheels, or "".
std::string FaultedWheels(const Telemetry& t, const ChassisKinematics& kinematics) {
  std::string which;
  for (std::size_t i = 0; i < t.wheel_count && i < kinematics.wheel_count(); ++i) {
    if (t.wheels[i].fault != DriveFault::kNone) {
      which += (which.empty() ? " (" : ", ") + kinematics.wheels()[i].name + ": " + std::string(DriveFaultName(t.wheels[i].fault));
    }
  }
  return which.empty() ? which : which + ")";
}

// Motion is refused while e-stopped or faulted: the loop would refuse it too,
// but the caller deserves to hear why.
ApiError EStopLatched() {
  return MakeError(409, "estop_latched", "The e-stop is latched; clear it with DELETE /api/v1/estop before sending motion.");
}

// The e-stop is decided on the loop's latch, not on telemetry (which lags a
// cycle), so a reply never contradicts an e-stop or a clear already answered.
std::optional<ApiError> MotionConflict(const ControlLoop& loop, const Telemetry& t, const ChassisKinematics& kinematics) {
  if (loop.estop_latched()) return EStopLatched();
  if (t.mode == Mode::kFault) {
    return MakeError(409, "fault_active",
                     "A drive fault is active" + FaultedWheels(t, kinematics) +
                         "; clear it with POST /api/v1/faults/clear before sending motion.");
  }
  return std::nullopt;
}

// A plan needs no re-sending, so a twist stream must not override it by accident.
std::optional<ApiError> PlanConflict(const Telemetry& t, bool preempt) {
  const bool running = t.plan.state == PlanState::kRunning || t.plan.state == PlanState::kSettling;
  if (!running || preempt) return std::nullopt;
  return MakeError(409, "plan_active",
                   "A planned motion (plan " + std::to_string(t.plan.id) +
                       ") is running; send \"preempt\": true to replace it, or POST /api/v1/cmd/stop to cancel it.");
}

Result<Ok> Submit(ControlLoop& loop, CommandKind kind, SourceId source) {
  Command command;
  command.kind = kind;
  command.source = source;
  if (!loop.TrySubmit(command)) return QueueFull();
  return Ok{};
}

}  // namespace

json MotionReply::ToJson() const {
  json speeds = json::array();
  for (Eigen::Index i = 0; i < wheel_speed_rad_s.size(); ++i) speeds.push_back(wheel_speed_rad_s[i]);
  return {{"accepted", true}, {"wheel_speeds_rad_s", speeds}, {"scale", scale}, {"twist", TwistToJson(twist)}};
}

CommandService::CommandService(ControlLoop& loop, ConfigStore& config) : loop_(loop), config_(config), motion_(loop, config) {}

Result<MotionReply> CommandService::Twist(const json& body, SourceId source) {
  TwistRequest request;
  bool preempt = false;
  try {
    FieldReader reader(body);
    request = ReadTwist(reader);
    preempt = reader.Flag("preempt", false);
    reader.Finish();
  } catch (const RequestError& e) {
    return e.error();
  }
  const auto kinematics = config_.kinematics();
  const Telemetry t = loop_.ReadTelemetry();
  if (auto conflict = MotionConflict(loop_, t, *kinematics)) return *conflict;
  if (auto conflict = PlanConflict(t, preempt)) return *conflict;

  // The preview uses the heading the loop has now; the loop itself re-applies
  // H(phi) every cycle for a world-frame twist.
  const BodyTwist twist_B = request.world ? WorldToBody(WorldTwist{request.wz, request.vx, request.vy}, t.pose.theta_rad)
                                          : BodyTwist{request.wz, request.vx, request.vy};
  const SaturatedTwist saturated = SaturateTwist(*kinematics, twist_B);

  Command command;
  command.kind = CommandKind::kTwist;
  command.frame = request.world ? Frame::kWorld : Frame::kBody;
  command.twist = {request.wz, request.vx, request.vy};
  command.source = source;
  command.preempt = preempt;
  if (!loop_.TrySubmit(command)) return QueueFull();
  // An e-stop answered while this command was on its way: the loop applies
  // the latch before it drains the queue, so it will refuse this one too.
  if (loop_.estop_latched()) return EStopLatched();
  return MotionReply{saturated.wheels.wheel_speed_rad_s, saturated.wheels.scale, saturated.twist};
}

Result<MotionReply> CommandService::Wheels(const json& body, SourceId source) {
  const auto kinematics = config_.kinematics();
  WheelVector wheel_speed_rad_s;
  bool preempt = false;
  try {
    FieldReader reader(body);
    wheel_speed_rad_s = reader.Numbers("wheel_speeds_rad_s", kinematics->wheel_count(), kMaxWheelSpeedRequest_rad_s);
    preempt = reader.Flag("preempt", false);
    reader.Finish();
  } catch (const RequestError& e) {
    return e.error();
  }
  const Telemetry t = loop_.ReadTelemetry();
  if (auto conflict = MotionConflict(loop_, t, *kinematics)) return *conflict;
  if (auto conflict = PlanConflict(t, preempt)) return *conflict;

  const SaturatedWheelSpeeds saturated = DesaturateWheelSpeeds(wheel_speed_rad_s, kinematics->max_wheel_speed_rad_s());
  Command command;
  command.kind = CommandKind::kWheels;
  command.wheel_count = static_cast<std::uint8_t>(wheel_speed_rad_s.size());
  for (Eigen::Index i = 0; i < wheel_speed_rad_s.size(); ++i) {
    command.wheel_speed_rad_s[static_cast<std::size_t>(i)] = wheel_speed_rad_s[i];
  }
  command.source = source;
  command.preempt = preempt;
  if (!loop_.TrySubmit(command)) return QueueFull();
  if (loop_.estop_latched()) return EStopLatched();
  return MotionReply{saturated.wheel_speed_rad_s, saturated.scale, kinematics->Forward(saturated.wheel_speed_rad_s).twist};
}

Result<Ok> CommandService::Stop(SourceId source) { return Submit(loop_, CommandKind::kStop, source); }

Result<Ok> CommandService::EStop(SourceId /*source*/) {
  loop_.RequestEStop();  // never queued, never refused
  return Ok{};
}

Result<Ok> CommandService::EStopClear(SourceId /*source*/) {
  loop_.RequestEStopClear();
  return Ok{};
}

Result<FaultClearReply> CommandService::FaultsClear(SourceId source) {
  const Telemetry before = loop_.ReadTelemetry();
  Result<Ok> submitted = Submit(loop_, CommandKind::kFaultClear, source);
  if (const auto* error = std::get_if<ApiError>(&submitted)) return *error;
  if (before.mode != Mode::kFault) return FaultClearReply{};

  const auto deadline = std::chrono::steady_clock::now() + kFaultClearWait;
  Telemetry now = before;
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(kFaultClearPoll);
    now = loop_.ReadTelemetry();
    if (now.seq >= before.seq + kFaultClearCycles) break;
  }
  // The drive is carrying the reset out (it completes, or fails, later).
  if (now.mode == Mode::kFault && now.fault_reset_pending) return FaultClearReply{true};
  if (now.mode == Mode::kFault) {
    return MakeError(409, "fault_persists",
                     "The drive still reports a fault after the clear" + FaultedWheels(now, *config_.kinematics()) +
                         "; fix the cause and retry.");
  }
  return FaultClearReply{};
}

Result<Ok> CommandService::OdometryReset(const json& body, SourceId source) {
  Command command;
  command.kind = CommandKind::kOdometryReset;
  command.source = source;
  try {
    FieldReader reader(body, /*body_optional=*/true);
    command.pose.x_m = reader.Number("x", 0.0, kMaxPositionRequest_m);
    command.pose.y_m = reader.Number("y", 0.0, kMaxPositionRequest_m);
    command.pose.theta_rad = WrapAngle(reader.Number("theta", 0.0, kMaxPositionRequest_m));
    reader.Finish();
  } catch (const RequestError& e) {
    return e.error();
  }
  if (!loop_.TrySubmit(command)) return QueueFull();
  return Ok{};
}

void CommandService::ReleaseCommander(SourceId source) {
  // Best effort: if the queue is full the watchdog stops the robot anyway.
  (void)Submit(loop_, CommandKind::kCommanderLost, source);
}

}  // namespace mecanumd::server
