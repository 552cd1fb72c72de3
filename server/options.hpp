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

struct Options {
  std::string config_path{kDefaultConfigPath};
  std::optional<std::string> bind;
  std::optional<int> port;
  std::optional<int> ws_port;
  std::optional<std::string> log_level;
  bool allow_remote_without_token{false};
  bool help{false};
  bool version{false};
};

/// Parses argv (without argv[0]). Accepts "--flag value" and "--flag=value".
/// Throws OptionsError naming the flag and the rule.
[[nodiscard]] Options ParseOptions(const std::vector<std::string>& args);

/// The --help text.
[[nodiscard]] std::string Usage();

/// Applies the flags and MECANUMD_TOKEN (`env_token`, empty = unset) to a
/// loaded config, then checks the start-up rules: ports differ (unless 0),
/// and a non-loopback bind needs a token or allow_remote_without_token.
/// Throws OptionsError.
[[nodiscard]] RobotConfig ApplyOptions(RobotConfig config, const Options& options, const std::optional<std::string>& env_token);

/// True for 127.0.0.0/8, ::1 and "localhost".
[[nodiscard]] bool IsLoopback(const std::string& address);

}  // namespace mecanumd::server
