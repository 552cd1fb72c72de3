#pragma once
// RobotConfig <-> JSON (the schema of config/*.json and GET /api/v1/config).

#include "core/config/robot_config.hpp"

#include <nlohmann/json_fwd.hpp>

#include <stdexcept>
#include <string>

namespace mecanumd {

/// A config error: `path` is a JSON pointer ("/wheels/2/gamma_deg"), `rule` a
/// sentence. what() is "SOURCE: PATH: RULE", e.g.
/// "config/x.json: /wheels/2/gamma_deg: must be between -89 and 89 (got 91)".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& source, std::string path, std::string rule)
      : std::runtime_error(source + ": " + path + ": " + rule), path_(std::move(path)), rule_(std::move(rule)) {}
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const std::string& rule() const { return rule_; }

 private:
  std::string path_;
  std::string rule_;
};

/// Parses and validates a whole config (unknown fields refused, every number
/// finite, geometry checked by ValidateLayout). `source` names the origin in
/// messages (a file path). Throws ConfigError.
[[nodiscard]] RobotConfig ConfigFromJson(const nlohmann::json& j, const std::string& source);

/// Reads a file and parses it. Throws ConfigError (also for unreadable files and invalid JSON).
[[nodiscard]] RobotConfig LoadConfigFile(const std::string& path);

/// The effective config in the same schema as the file.
[[nodiscard]] nlohmann::json ConfigToJson(const RobotConfig& config);

/// The rule a server.allowed_hosts entry breaks ("" if none): a host name
/// (letters, digits, '-', '.', '_'), no scheme, port or path.
[[nodiscard]] std::string AllowedHostRule(const std::string& host);
/// A VDA 5050 topic level (interfaceName, manufacturer, serialNumber): 1..128
/// characters of A-Z a-z 0-9 _ . : - (VDA 5050 6.3). Empty string when ok, else the broken rule.
[[nodiscard]] std::string VdaTopicLevelRule(const std::string& value);
/// The rule a server.allowed_origins entry breaks ("" if none): exactly
/// "http://HOST[:PORT]" or "https://HOST[:PORT]", as a browser sends it.
[[nodiscard]] std::string AllowedOriginRule(const std::string& origin);

/// Applies a partial object (RFC 7396 merge patch on the JSON form; arrays of
/// wheels patched element-wise by index) and validates the result. Throws
/// ConfigError (source "patch") for invalid values. `changed_start_only`
/// receives the JSON path of the first field that only applies at start
/// (geometry, loop, drive, server, websocket) if the patch changes one.
[[nodiscard]] RobotConfig ApplyConfigPatch(const RobotConfig& current, const nlohmann::json& patch,
                                           std::string* changed_start_only);

}  // namespace mecanumd
