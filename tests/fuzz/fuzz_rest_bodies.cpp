// libFuzzer target: the REST body parser and the validation of every mutating
// endpoint, through the code path the HTTP routes take (ParseBody, then the
// CommandService call or ConfigStore::Patch) on a real control loop with the
// simulated drive in stepping mode.
//
// Input: records separated by NUL bytes; a record's first byte selects the
// endpoint (kEndpoints below, modulo their count), the rest is the body.
// The loop steps one cycle after each record, so queued commands drain and a
// sequence (e-stop, then a twist; a patch, then wheels) is exercised.

#include "server/request_json.hpp"
#include "tests/fuzz/fuzz_support.hpp"

#include <array>
#include <variant>

namespace {

using mecanumd::BodyTwist;
using mecanumd::LiveLimits;
using mecanumd::Mode;
using mecanumd::WheelVector;
using mecanumd::fuzz::CheckError;
using mecanumd::fuzz::Rig;
using mecanumd::server::ApiError;
using mecanumd::server::MotionReply;
using mecanumd::server::Ok;
using mecanumd::server::RequestError;
using nlohmann::json;

constexpr mecanumd::SourceId kRest = 0;

enum class Endpoint : std::uint8_t { kTwist, kWheels, kOdometryReset, kStop, kEStop, kEStopClear, kFaultsClear, kConfigPatch };
constexpr std::array<const char*, 8> kEndpoints{"POST /api/v1/cmd/twist", "POST /api/v1/cmd/wheels", "POST /api/v1/odometry/reset",
                                               "POST /api/v1/cmd/stop",  "POST /api/v1/estop",      "DELETE /api/v1/estop",
                                               "POST /api/v1/faults/clear", "PATCH /api/v1/config"};

bool Finite(const BodyTwist& t) { return std::isfinite(t.vx_m_s) && std::isfinite(t.vy_m_s) && std::isfinite(t.wz_rad_s); }

// An accepted motion reply: 0 <= scale <= 1, finite, every wheel within its current limit.
void CheckMotion(const MotionReply& r, const Rig& rig, const char* where) {
  FUZZ_CHECK(std::isfinite(r.scale) && r.scale >= 0.0 && r.scale <= 1.0, std::string(where) + ": scale " + std::to_string(r.scale));
  FUZZ_CHECK(Finite(r.twist), std::string(where) + ": reply twist not finite");
  const LiveLimits limits = rig.store.live_limits();
  FUZZ_CHECK(static_cast<std::size_t>(r.wheel_speed_rad_s.size()) == limits.wheel_count, std::string(where) + ": wheel count");
  for (std::size_t i = 0; i < limits.wheel_count; ++i) {
    const double u = r.wheel_speed_rad_s[static_cast<Eigen::Index>(i)];
    FUZZ_CHECK(std::isfinite(u) && std::abs(u) <= limits.max_wheel_speed_rad_s[i] * (1.0 + 1e-9),
               std::string(where) + ": wheel " + std::to_string(i) + " speed " + std::to_string(u));
  }
  // The reply is serialisable (the route dumps it).
  (void)r.ToJson().dump();
}

// The live limits never leave the start-up envelope.
void CheckEnvelope(const Rig& rig) {
  const LiveLimits now = rig.store.live_limits();
  const LiveLimits& e = rig.store.envelope();
  FUZZ_CHECK(now.wheel_count == e.wheel_count, "wheel count changed");
  for (std::size_t i = 0; i < e.wheel_count; ++i) {
    FUZZ_CHECK(now.max_wheel_speed_rad_s[i] > 0.0 && now.max_wheel_speed_rad_s[i] <= e.max_wheel_speed_rad_s[i], "speed limit outside envelope");
    FUZZ_CHECK(now.max_accel_rad_s2[i] > 0.0 && now.max_accel_rad_s2[i] <= e.max_accel_rad_s2[i], "accel limit outside envelope");
  }
  FUZZ_CHECK(now.motion.stop_decel_rad_s2 >= e.motion.stop_decel_rad_s2, "stop decel outside envelope");
  FUZZ_CHECK(now.motion.estop_decel_rad_s2 >= e.motion.estop_decel_rad_s2, "estop decel outside envelope");
  FUZZ_CHECK(now.motion.watchdog_s > 0.0 && now.motion.watchdog_s <= e.motion.watchdog_s, "watchdog outside envelope");
  // The kinematics the pure endpoints use carry the same limits.
  const auto kinematics = rig.store.kinematics();
  for (std::size_t i = 0; i < e.wheel_count; ++i) {
    FUZZ_CHECK(kinematics->max_wheel_speed_rad_s()[static_cast<Eigen::Index>(i)] == now.max_wheel_speed_rad_s[i],
               "kinematics limits differ from the config's");
  }
}

// A motion request's (wz, vx, vy) as the loop should hold it, from a body the service accepted.
std::array<double, 3> RequestedTwist(const json& body) {
  return {body.value("wz", 0.0), body.value("vx", 0.0), body.value("vy", 0.0)};
}

void HandleRecord(Rig& rig, std::string_view record) {
  if (record.empty()) return;
  const auto endpoint = static_cast<Endpoint>(static_cast<std::uint8_t>(record[0]) % kEndpoints.size());
  const char* where = kEndpoints[static_cast<std::size_t>(endpoint)];
  const std::string_view text = record.substr(1);

  const mecanumd::RobotConfig config_before = rig.store.config();
  const bool latched_before = rig.loop.estop_latched();

  // The router parses every body the same way before the handler runs.
  json body;
  try {
    body = mecanumd::server::ParseBody(text);
  } catch (const RequestError& e) {
    CheckError(e.error(), where);
    FUZZ_CHECK(e.error().status == 400, std::string(where) + ": parse error status");
    FUZZ_CHECK(e.error().code == "invalid_json" || e.error().code == "not_finite", std::string(where) + ": parse error code " + e.error().code);
    FUZZ_CHECK(rig.store.config() == config_before, "a refused body changed the config");
    return;
  }
  // Refused bodies are quoted in messages; quoting must cope with anything parsed.
  (void)mecanumd::server::Quote(body);

  bool refused = false;
  const auto expect_error = [&](const ApiError& e, std::initializer_list<int> statuses) {
    CheckError(e, where);
    bool known = false;
    for (int s : statuses) known = known || e.status == s;
    FUZZ_CHECK(known, std::string(where) + ": unexpected status " + std::to_string(e.status) + " " + e.code);
    refused = true;
  };
  // stop, estop and faults/clear take no body fields; the route checks first.
  const auto no_fields = [&]() {
    try {
      mecanumd::server::RequireNoFields(body);
      return true;
    } catch (const RequestError& e) {
      expect_error(e.error(), {400});
      return false;
    }
  };

  switch (endpoint) {
    case Endpoint::kTwist:
    case Endpoint::kWheels: {
      auto r = endpoint == Endpoint::kTwist ? rig.commands.Twist(body, kRest) : rig.commands.Wheels(body, kRest);
      if (const auto* e = std::get_if<ApiError>(&r)) {
        expect_error(*e, {400, 409, 503});
        if (e->status == 409) FUZZ_CHECK(latched_before || rig.loop.ReadTelemetry().mode == Mode::kFault, "409 without e-stop or fault");
        break;
      }
      FUZZ_CHECK(!latched_before, std::string(where) + ": motion accepted while e-stopped");
      CheckMotion(std::get<MotionReply>(r), rig, where);
      // Nothing accepted is lost: after the next cycle the loop holds this command.
      rig.Step();
      const mecanumd::Telemetry t = rig.loop.ReadTelemetry();
      if (t.mode != Mode::kFault && !rig.loop.estop_latched()) {
        if (endpoint == Endpoint::kTwist) {
          FUZZ_CHECK(t.command_kind == mecanumd::ActiveCommand::kTwist && t.command_twist == RequestedTwist(body),
                     "accepted twist not held by the loop");
        } else {
          FUZZ_CHECK(t.command_kind == mecanumd::ActiveCommand::kWheels, "accepted wheel speeds not held by the loop");
        }
      }
      break;
    }
    case Endpoint::kOdometryReset: {
      auto r = rig.commands.OdometryReset(body, kRest);
      if (const auto* e = std::get_if<ApiError>(&r)) expect_error(*e, {400, 503});
      break;
    }
    case Endpoint::kStop:
      if (no_fields()) {
        auto r = rig.commands.Stop(kRest);
        if (const auto* e = std::get_if<ApiError>(&r)) expect_error(*e, {503});
      }
      break;
    case Endpoint::kEStop:
      if (no_fields()) {
        FUZZ_CHECK(std::holds_alternative<Ok>(rig.commands.EStop(kRest)), "e-stop refused");
        FUZZ_CHECK(rig.loop.estop_latched(), "e-stop answered but not latched");
      }
      break;
    case Endpoint::kEStopClear:  // DELETE: the body is never read
      FUZZ_CHECK(std::holds_alternative<Ok>(rig.commands.EStopClear(kRest)), "e-stop clear refused");
      FUZZ_CHECK(!rig.loop.estop_latched(), "e-stop clear answered but still latched");
      break;
    case Endpoint::kFaultsClear:
      // In fault mode the service waits for the loop thread (200 ms), which
      // stepping mode does not have; the simulated drive here never faults.
      if (rig.loop.ReadTelemetry().mode != Mode::kFault && no_fields()) {
        auto r = rig.commands.FaultsClear(kRest);
        if (const auto* e = std::get_if<ApiError>(&r)) expect_error(*e, {409, 503});
      }
      break;
    case Endpoint::kConfigPatch: {
      const LiveLimits limits_before = rig.store.live_limits();
      auto r = rig.store.Patch(body, rig.loop);
      if (const auto* e = std::get_if<ApiError>(&r)) {
        expect_error(*e, {400, 409, 422, 503});
        if (e->status == 409 || e->status == 422) FUZZ_CHECK(e->field && e->field->front() == '/', "409/422 without a JSON path");
        const LiveLimits after = rig.store.live_limits();
        FUZZ_CHECK(after.max_wheel_speed_rad_s == limits_before.max_wheel_speed_rad_s &&
                       after.max_accel_rad_s2 == limits_before.max_accel_rad_s2 && after.motion == limits_before.motion,
                   "a refused patch changed the live limits");
      } else {
        FUZZ_CHECK(std::get<json>(r) == rig.store.ConfigJson(), "patch reply differs from GET /api/v1/config");
        (void)std::get<json>(r).dump();
      }
      CheckEnvelope(rig);
      break;
    }
  }
  if (refused || endpoint != Endpoint::kConfigPatch) {
    FUZZ_CHECK(rig.store.config() == config_before, std::string(where) + ": the config changed");
  }
  if (refused) FUZZ_CHECK(rig.loop.estop_latched() == latched_before, std::string(where) + ": a refused request moved the e-stop latch");
  rig.Step();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Rig& rig = Rig::Shared();
  for (std::string_view record : mecanumd::fuzz::SplitRecords(data, size)) HandleRecord(rig, record);
  return 0;
}
