#include "server/config_store.hpp"

#include "core/config/config_json.hpp"
#include "core/loop/control_loop.hpp"
#include "server/request_json.hpp"

namespace mecanumd::server {

using nlohmann::json;

namespace {

// RFC 7396 would read null as "remove the field", which for a limit silently
// means "back to the default". The live fields need a value, so null is refused.
void RefuseNullLimits(const json& patch) {
  const auto refuse = [](const std::string& path) {
    throw RequestError(MakeError(400, "invalid_type", "Field \"" + path + "\" must be a number, got null.", path));
  };
  if (patch.contains("limits") && patch["limits"].is_object()) {
    for (const auto& [k, v] : patch["limits"].items()) {
      if (v.is_null()) refuse("/limits/" + k);
    }
  }
  if (patch.contains("wheels") && patch["wheels"].is_array()) {
    for (std::size_t i = 0; i < patch["wheels"].size(); ++i) {
      const json& w = patch["wheels"][i];
      if (!w.is_object()) continue;
      for (const auto& [k, v] : w.items()) {
        if (v.is_null()) refuse("/wheels/" + std::to_string(i) + "/" + k);
      }
    }
  }
}

std::vector<std::string> WheelNames(const RobotConfig& config) {
  std::vector<std::string> names;
  for (const auto& w : config.wheels) names.push_back(w.name);
  return names;
}

std::string Number(double v) {
  json j = v;
  return j.dump();
}

ApiError OutsideEnvelope(const std::string& field, const std::string& rule, double envelope, double got) {
  return MakeError(422, "outside_envelope",
                   "Field " + field + " must be " + rule + " " + Number(envelope) + ", its value in the config file read at start-up (got " +
                       Number(got) + "). A live change may tighten a limit or restore it up to that envelope, never beyond; a wider "
                       "envelope needs a restart with a new config file.",
                   field);
}

// The first live limit of `next` outside `envelope`, if any.
std::optional<ApiError> CheckEnvelope(const LiveLimits& next, const LiveLimits& envelope) {
  for (std::size_t i = 0; i < envelope.wheel_count; ++i) {
    const std::string at = "/wheels/" + std::to_string(i) + "/";
    if (next.max_wheel_speed_rad_s[i] > envelope.max_wheel_speed_rad_s[i]) {
      return OutsideEnvelope(at + "max_wheel_speed_rad_s", "at most", envelope.max_wheel_speed_rad_s[i], next.max_wheel_speed_rad_s[i]);
    }
    if (next.max_accel_rad_s2[i] > envelope.max_accel_rad_s2[i]) {
      return OutsideEnvelope(at + "max_accel_rad_s2", "at most", envelope.max_accel_rad_s2[i], next.max_accel_rad_s2[i]);
    }
  }
  const MotionLimits& m = next.motion;
  const MotionLimits& e = envelope.motion;
  if (m.stop_decel_rad_s2 < e.stop_decel_rad_s2) {
    return OutsideEnvelope("/limits/stop_decel_rad_s2", "at least", e.stop_decel_rad_s2, m.stop_decel_rad_s2);
  }
  if (m.estop_decel_rad_s2 < e.estop_decel_rad_s2) {
    return OutsideEnvelope("/limits/estop_decel_rad_s2", "at least", e.estop_decel_rad_s2, m.estop_decel_rad_s2);
  }
  if (m.watchdog_s > e.watchdog_s) return OutsideEnvelope("/limits/watchdog_s", "at most", e.watchdog_s, m.watchdog_s);
  return std::nullopt;
}

}  // namespace

ConfigStore::ConfigStore(RobotConfig config)
    : config_(std::move(config)),
      kinematics_(std::make_shared<const ChassisKinematics>(config_.wheels)),
      envelope_(LiveLimitsFromConfig(config_)),
      wheel_names_(WheelNames(config_)) {}

json ConfigStore::EnvelopeJson() const {
  json wheels = json::array();
  for (std::size_t i = 0; i < envelope_.wheel_count; ++i) {
    wheels.push_back({{"name", wheel_names_[i]},
                      {"max_wheel_speed_rad_s", envelope_.max_wheel_speed_rad_s[i]},
                      {"max_accel_rad_s2", envelope_.max_accel_rad_s2[i]}});
  }
  return {{"wheels", wheels},
          {"limits",
           {{"stop_decel_rad_s2", envelope_.motion.stop_decel_rad_s2},
            {"estop_decel_rad_s2", envelope_.motion.estop_decel_rad_s2},
            {"watchdog_s", envelope_.motion.watchdog_s}}},
          {"rule",
           "max_wheel_speed_rad_s, max_accel_rad_s2 and watchdog_s at most, stop_decel_rad_s2 and estop_decel_rad_s2 at "
           "least, these start-up values"}};
}

json ConfigStore::ConfigJson() const {
  json j = ConfigToJson(config());
  j["envelope"] = EnvelopeJson();
  return j;
}

RobotConfig ConfigStore::config() const {
  std::lock_guard lock(mutex_);
  return config_;
}

std::shared_ptr<const ChassisKinematics> ConfigStore::kinematics() const {
  std::lock_guard lock(mutex_);
  return kinematics_;
}

LiveLimits ConfigStore::live_limits() const {
  std::lock_guard lock(mutex_);
  return LiveLimitsFromConfig(config_);
}

void ConfigStore::SetBoundPorts(int http_port, int ws_port) {
  std::lock_guard lock(mutex_);
  config_.server.port = http_port;
  config_.server.ws_port = ws_port;
}

std::variant<json, ApiError> ConfigStore::Patch(const json& patch, ControlLoop& loop) {
  if (!patch.is_object()) {
    return MakeError(400, "invalid_body", "The config patch must be a JSON object, got " + Quote(patch) + ".");
  }
  try {
    RefuseNullLimits(patch);
  } catch (const RequestError& e) {
    return e.error();
  }
  std::lock_guard lock(mutex_);
  std::string start_only;
  RobotConfig next;
  try {
    next = ApplyConfigPatch(config_, patch, &start_only);
  } catch (const ConfigError& e) {
    return MakeError(400, "invalid_config", "Invalid config patch at " + e.path() + ": " + e.rule() + ".", e.path());
  } catch (const json::exception& e) {
    return MakeError(400, "invalid_config", std::string("Invalid config patch: ") + e.what() + ".");
  }
  if (!start_only.empty()) {
    return MakeError(409, "start_only_field",
                     "Field " + start_only +
                         " applies only at start-up; only /limits/*, /description and the wheels' max_wheel_speed_rad_s and "
                         "max_accel_rad_s2 change live. Edit the config file and restart.",
                     start_only);
  }
  Command command;
  command.kind = CommandKind::kSetLimits;
  command.limits = LiveLimitsFromConfig(next);
  if (auto outside = CheckEnvelope(command.limits, envelope_)) return *outside;
  if (!loop.TrySubmit(command)) {
    return MakeError(503, "queue_full", "The control loop's command queue is full; nothing was changed. Retry shortly.");
  }
  auto kinematics = std::make_shared<const ChassisKinematics>(next.wheels);
  config_ = std::move(next);
  kinematics_ = std::move(kinematics);
  json out = ConfigToJson(config_);
  out["envelope"] = EnvelopeJson();
  return out;
}

}  // namespace mecanumd::server
