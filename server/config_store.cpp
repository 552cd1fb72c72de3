#include "server/config_store.hpp"

#include "core/config/config_json.hpp"
#include "core/loop/control_loop.hpp"
#include "server/request_json.hpp"

namespace mecanumd::server {

using nlohmann::json;

namespace {

// RFC 7386 would read null as "remove the field", which for a limit silently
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

}  // namespace

ConfigStore::ConfigStore(RobotConfig config)
    : config_(std::move(config)), kinematics_(std::make_shared<const ChassisKinematics>(config_.wheels)) {}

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
  if (!loop.TrySubmit(command)) {
    return MakeError(503, "queue_full", "The control loop's command queue is full; nothing was changed. Retry shortly.");
  }
  auto kinematics = std::make_shared<const ChassisKinematics>(next.wheels);
  config_ = std::move(next);
  kinematics_ = std::move(kinematics);
  return ConfigToJson(config_);
}

}  // namespace mecanumd::server
