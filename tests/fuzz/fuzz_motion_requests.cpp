// libFuzzer target: the planned-motion requests (POST /api/v1/cmd/goto,
// /api/v1/cmd/path, /api/v1/motion/plan and the WebSocket goto/path
// messages): MotionService's parsing, the planner (path blending, TOPP-RA
// under every wheel's limits) and the hand-over to a real control loop
// running its thread on the simulated drive.
//
// Input: records separated by NUL bytes; a record's first byte picks the call
// ('0' + n % 3: plan preview, goto, path; goto and path as the WebSocket calls
// them, not waiting for rest), the rest is the JSON body.
//
// Asserts: nothing throws; a body that does not parse is 400 invalid_json or
// not_finite; every error is 400 or 422 (preview), or 400, 409, 422 or 503
// (goto, path), with a code, a message and a non-empty field when it names
// one; an accepted plan has a positive id, a finite duration and path length,
// a finite goal, and a preview's samples are finite, in time order, and never
// use more than the whole of a wheel's limit; every reply serialises; after
// each request the loop's telemetry is finite and every wheel command within
// its limit, and GET /api/v1/motion's JSON serialises.

#include "server/request_json.hpp"
#include "tests/fuzz/fuzz_support.hpp"

#include <chrono>
#include <thread>

namespace {

using mecanumd::fuzz::CheckError;
using mecanumd::fuzz::PaperConfig;
using nlohmann::json;
namespace server = mecanumd::server;
using namespace std::chrono_literals;

constexpr mecanumd::SourceId kSource = 2;

// The loop runs its thread (a plan is handed over only to a cycling loop);
// one rig for the process, brought to rest at the origin before each input.
struct MotionRig {
  MotionRig() : loop(PaperConfig(), mecanumd::MakeDrive(PaperConfig())), store(PaperConfig()), commands(loop, store) {
    loop.Start();
    (void)loop.RunThread();
  }
  void Reset() {
    (void)commands.EStopClear(kSource);
    (void)commands.Stop(kSource);
    const auto deadline = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < deadline) {
      const mecanumd::Telemetry t = loop.ReadTelemetry();
      if (t.mode == mecanumd::Mode::kIdle) break;
      std::this_thread::sleep_for(200us);
    }
    (void)commands.OdometryReset(nullptr, kSource);
  }
  void CheckTelemetry() const {
    const mecanumd::Telemetry t = loop.ReadTelemetry();
    FUZZ_CHECK(std::isfinite(t.pose.x_m) && std::isfinite(t.pose.y_m) && std::isfinite(t.pose.theta_rad), "pose finite");
    FUZZ_CHECK(std::isfinite(t.saturation_scale) && t.saturation_scale >= 0.0 && t.saturation_scale <= 1.0, "scale");
    const mecanumd::LiveLimits& envelope = store.envelope();
    for (std::size_t i = 0; i < t.wheel_count; ++i) {
      const double c = t.wheels[i].command_rad_s;
      FUZZ_CHECK(std::isfinite(c) && std::abs(c) <= envelope.max_wheel_speed_rad_s[i] * (1.0 + 1e-9),
                 "wheel " + std::to_string(i) + " command " + std::to_string(c));
    }
  }
  mecanumd::ControlLoop loop;
  server::ConfigStore store;
  server::CommandService commands;
};

MotionRig& Rig() {
  static MotionRig* rig = new MotionRig();  // never destroyed: the loop thread runs until exit
  return *rig;
}

bool Finite(const json& j) { return j.is_number() && std::isfinite(j.get<double>()); }

void CheckPose(const json& p, const char* what) {
  FUZZ_CHECK(p.is_object() && Finite(p["x"]) && Finite(p["y"]) && Finite(p["theta"]), std::string(what) + ": " + p.dump());
}

void CheckPlanReply(const json& r, bool preview) {
  FUZZ_CHECK(Finite(r["duration_s"]) && r["duration_s"].get<double>() >= 0.0, "duration " + r.dump());
  FUZZ_CHECK(Finite(r["path_length"]) && r["path_length"].get<double>() >= 0.0, "path_length");
  CheckPose(r["start"], "start");
  CheckPose(r["goal"], "goal");
  if (!preview) {
    FUZZ_CHECK(r["accepted"] == true && r["plan_id"].is_number_unsigned() && r["plan_id"].get<std::uint64_t>() > 0, "plan id " + r.dump());
    return;
  }
  double last_t = -1.0;
  for (const json& s : r["samples"]) {
    FUZZ_CHECK(Finite(s["t_s"]) && s["t_s"].get<double>() >= last_t, "samples in time order");
    last_t = s["t_s"].get<double>();
    CheckPose(s["pose"], "sample pose");
    const json& tw = s["twist_world"];
    FUZZ_CHECK(Finite(tw["vx"]) && Finite(tw["vy"]) && Finite(tw["wz"]), "sample twist");
    FUZZ_CHECK(Finite(s["limit_ratio"]) && s["limit_ratio"].get<double>() <= 1.0 + 1e-6,
               "a sample over a wheel's whole limit: " + s.dump());
  }
}

void HandleRecord(MotionRig& rig, std::string_view record) {
  if (record.empty()) return;
  const int call = (static_cast<unsigned char>(record[0]) - '0' + 300) % 3;
  json body;
  try {
    body = server::ParseBody(record.substr(1));
  } catch (const server::RequestError& e) {
    CheckError(e.error(), "parse");
    FUZZ_CHECK(e.error().status == 400 && (e.error().code == "invalid_json" || e.error().code == "not_finite" || e.error().code == "missing_body"),
               "parse error " + e.error().code);
    return;
  }
  std::variant<json, server::ApiError> result;
  try {
    server::MotionService& motion = rig.commands.motion();
    result = call == 0 ? motion.Preview(body) : call == 1 ? motion.Goto(body, kSource, false) : motion.Path(body, kSource, false);
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, std::string("threw: ") + e.what());
  }
  if (const auto* e = std::get_if<server::ApiError>(&result)) {
    CheckError(*e, "motion");
    const bool allowed = e->status == 400 || e->status == 422 || (call != 0 && (e->status == 409 || e->status == 503));
    FUZZ_CHECK(allowed, "status " + std::to_string(e->status) + " " + e->code + ": " + e->message);
    (void)e->ToJson().dump(-1, ' ', false, json::error_handler_t::replace);
  } else {
    const json& r = std::get<json>(result);
    CheckPlanReply(r, call == 0);
    (void)r.dump(-1, ' ', false, json::error_handler_t::replace);
  }
  rig.CheckTelemetry();
  (void)rig.commands.motion().State().dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  MotionRig& rig = Rig();
  rig.Reset();
  for (std::string_view record : mecanumd::fuzz::SplitRecords(data, size, 4)) HandleRecord(rig, record);
  return 0;
}
