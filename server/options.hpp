#pragma once
// The mecanumd command line. Flags override the config file; the token comes
// from the file (server.token) or the environment (MECANUMD_TOKEN), never from
// a flag, so it does not show in `ps`.

#include "core/config/robot_config.hpp"

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace mecanumd::server {

/// A bad command line; what() is one line for the user.
class OptionsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr const char* kDefaultConfigPath = "config/paper_mecanum.json";
inline constexpr const char* kTokenEnvVar = "MECANUMD_TOKEN";
inline constexpr const char* kTokenFileEnvVar = "MECANUMD_TOKEN_FILE";
inline constexpr const char* kAllowedHostsEnvVar = "MECANUMD_ALLOWED_HOSTS";
inline constexpr const char* kAllowedOriginsEnvVar = "MECANUMD_ALLOWED_ORIGINS";
inline constexpr const char* kMqttPasswordEnvVar = "MECANUMD_MQTT_PASSWORD";

/// The environment variables mecanumd reads (unset = nullopt).
struct Environment {
  std::optional<std::string> token;            ///< MECANUMD_TOKEN
  std::optional<std::string> token_file;       ///< MECANUMD_TOKEN_FILE: a file holding the token (a mounted secret)
  std::optional<std::string> allowed_hosts;    ///< MECANUMD_ALLOWED_HOSTS: comma-separated
  std::optional<std::string> allowed_origins;  ///< MECANUMD_ALLOWED_ORIGINS: comma-separated
  std::optional<std::string> mqtt_password;    ///< MECANUMD_MQTT_PASSWORD: the fleet broker's password
};

/// Reads the variables above from the process environment.
[[nodiscard]] Environment ReadEnvironment();

struct Options {
  std::string config_path{kDefaultConfigPath};
  std::optional<std::string> bind;
  std::optional<int> port;
  std::optional<int> ws_port;
  std::optional<std::string> log_level;
  std::vector<std::string> allowed_hosts;    ///< --allowed-host, repeatable
  std::vector<std::string> allowed_origins;  ///< --allowed-origin, repeatable
  bool allow_remote_without_token{false};
  // VDA 5050 (the config's "fleet" section).
  bool fleet{false};                          ///< --fleet: enable the MQTT adapter
  std::optional<std::string> mqtt_broker;     ///< --mqtt-broker URL
  std::optional<std::string> mqtt_client_id;  ///< --mqtt-client-id
  std::optional<std::string> vda_interface;   ///< --vda-interface
  std::optional<std::string> vda_manufacturer;
  std::optional<std::string> vda_serial;
  std::optional<std::string> vda_map;
  std::optional<int> can_fd;                  ///< --can-fd: an inherited, open CAN socket
  bool help{false};
  bool version{false};
};

/// Parses argv (without argv[0]). Accepts "--flag value" and "--flag=value".
/// Throws OptionsError naming the flag and the rule.
[[nodiscard]] Options ParseOptions(const std::vector<std::string>& args);

/// The --help text.
[[nodiscard]] std::string Usage();

/// Applies the flags and the environment to a loaded config, then checks the
/// start-up rules: ports differ (unless 0), and a non-loopback bind needs a
/// token or allow_remote_without_token. The token: MECANUMD_TOKEN, else the
/// file named by MECANUMD_TOKEN_FILE, else server.token. Allowed hosts and
/// origins from the flags and the environment are added to the config's.
/// Throws OptionsError naming the flag or variable and the rule.
[[nodiscard]] RobotConfig ApplyOptions(RobotConfig config, const Options& options, const Environment& env);

/// The fleet broker's password: MECANUMD_MQTT_PASSWORD, else the file named by
/// fleet.password_file, else none. Throws OptionsError for an unreadable file.
[[nodiscard]] std::optional<std::string> FleetPassword(const FleetSettings& fleet, const Environment& env);

/// True for 127.0.0.0/8, ::1 and "localhost".
[[nodiscard]] bool IsLoopback(const std::string& address);

}  // namespace mecanumd::server
