#pragma once
// Command line of mecanum-kin: argv -> a plain Options value. No I/O here.

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace mecanumd::cli {

/// A mistake on the command line: main prints "mecanum-kin: " + what() and exits 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class Subcommand { kInverse, kForward, kMaxTwist, kRegion, kInfo };

/// Frame a requested twist is expressed in (B: body, W: world at heading theta).
enum class Frame { kBody, kWorld };

inline constexpr const char* kDefaultConfigPath = "config/paper_mecanum.json";

struct Options {
  std::string config_path{kDefaultConfigPath};  ///< relative to the working directory
  bool json{false};                             ///< machine-readable output
  bool help{false};
  Subcommand subcommand{Subcommand::kInfo};
  // inverse (the request) and max-twist (the direction); region uses wz only.
  double wz_rad_s{0.0};  ///< CCW +
  double vx_m_s{0.0};    ///< Fwd + (body) or along world x
  double vy_m_s{0.0};    ///< Left + (body) or along world y
  Frame frame{Frame::kBody};
  std::optional<double> theta_rad;  ///< chassis heading, only with Frame::kWorld
  std::vector<double> wheel_speed_rad_s;  ///< forward: signed, one per wheel in config order
};

/// Parses the arguments after argv[0]. Options may come before or after the
/// command; each takes "--name VALUE" or "--name=VALUE". Throws UsageError whose
/// message names the option and quotes the value it got.
[[nodiscard]] Options ParseOptions(const std::vector<std::string>& args);

/// Parses the whole of `text` as a finite decimal number (a leading '+' is
/// allowed). Throws UsageError "WHAT: not a number (got 'abc')", "... out of
/// range ..." (1e400) or "... must be finite ..." (nan, inf).
[[nodiscard]] double ParseFiniteNumber(const std::string& what, const std::string& text);

/// The --help text.
[[nodiscard]] const char* UsageText();

/// The command's name as typed ("max-twist").
[[nodiscard]] const char* SubcommandName(Subcommand s);

}  // namespace mecanumd::cli
