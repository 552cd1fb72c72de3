#pragma once
// The server's view of the effective config: the config as loaded plus live
// patches, with kinematics built from it for the pure endpoints. Guarded by a
// mutex on the server side only; the loop gets changes as a kSetLimits command.

#include "core/config/robot_config.hpp"
#include "core/kinematics/kinematics.hpp"
#include "core/loop/command.hpp"
#include "server/api_error.hpp"

#include <nlohmann/json.hpp>

#include <memory>
#include <mutex>
#include <variant>

namespace mecanumd {
class ControlLoop;
}

namespace mecanumd::server {

class ConfigStore {
 public:
  explicit ConfigStore(RobotConfig config);

  [[nodiscard]] RobotConfig config() const;
  /// Kinematics with the current (possibly patched) speed limits.
  [[nodiscard]] std::shared_ptr<const ChassisKinematics> kinematics() const;
  [[nodiscard]] LiveLimits live_limits() const;
  /// The safety envelope: the live limits of the config read at start-up. A
  /// patch may tighten limits and restore them up to it, never beyond.
  [[nodiscard]] const LiveLimits& envelope() const { return envelope_; }
  /// {"wheels":[{"name","max_wheel_speed_rad_s","max_accel_rad_s2"}],"limits":{...}} of envelope().
  [[nodiscard]] nlohmann::json EnvelopeJson() const;
  /// The effective config JSON with "envelope" added (GET /api/v1/config).
  [[nodiscard]] nlohmann::json ConfigJson() const;

  /// Validates a partial config; 400 for invalid values, 409 naming the field
  /// for start-only fields, 422 outside_envelope for a limit past the
  /// start-up envelope; on success submits kSetLimits to the loop and
  /// returns the new effective config JSON. Nothing changes on error.
  [[nodiscard]] std::variant<nlohmann::json, ApiError> Patch(const nlohmann::json& patch, ControlLoop& loop);

  /// Records the ports actually bound (after --port 0 / --ws-port 0), so the
  /// effective config reports them. Called once at start-up.
  void SetBoundPorts(int http_port, int ws_port);

 private:
  mutable std::mutex mutex_;
  RobotConfig config_;
  std::shared_ptr<const ChassisKinematics> kinematics_;
  const LiveLimits envelope_;
  const std::vector<std::string> wheel_names_;
};

}  // namespace mecanumd::server
