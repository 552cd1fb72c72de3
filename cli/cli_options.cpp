#include "cli/cli_options.hpp"

#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <system_error>

namespace mecanumd::cli {
namespace {

struct SubcommandInfo {
  Subcommand subcommand;
  std::set<std::string> options;  ///< options this command accepts besides the global ones
};

// The one table from command names to commands and their options.
const std::map<std::string, SubcommandInfo>& Subcommands() {
  static const std::map<std::string, SubcommandInfo> kTable{
      {"inverse", {Subcommand::kInverse, {"--vx", "--vy", "--wz", "--frame", "--theta"}}},
      {"forward", {Subcommand::kForward, {"--wheels"}}},
      {"max-twist", {Subcommand::kMaxTwist, {"--vx", "--vy", "--wz"}}},
      {"region", {Subcommand::kRegion, {"--wz"}}},
      {"info", {Subcommand::kInfo, {}}},
  };
  return kTable;
}

const std::set<std::string> kValueOptions{"--config", "--vx", "--vy", "--wz", "--frame", "--theta", "--wheels"};
const std::set<std::string> kFlagOptions{"--json", "--help"};

std::vector<double> ParseNumberList(const std::string& what, const std::string& text) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    values.push_back(ParseFiniteNumber(what + " value " + std::to_string(values.size() + 1), item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return values;
}

}  // namespace

const char* SubcommandName(Subcommand s) {
  for (const auto& [name, info] : Subcommands()) {
    if (info.subcommand == s) return name.c_str();
  }
  return "?";
}

double ParseFiniteNumber(const std::string& what, const std::string& text) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;  // from_chars refuses '+'; people type it
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec == std::errc::result_out_of_range) {
    throw UsageError(what + ": number out of range for a double (got '" + text + "')");
  }
  if (ec != std::errc() || ptr != end || begin == end) throw UsageError(what + ": not a number (got '" + text + "')");
  if (!std::isfinite(value)) throw UsageError(what + ": must be a finite number (got '" + text + "')");
  return value;
}

Options ParseOptions(const std::vector<std::string>& args) {
  Options o;
  std::optional<std::string> command;
  std::map<std::string, std::string> values;  // option -> its text, each at most once
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h") {
      o.help = true;
      continue;
    }
    if (arg.size() > 1 && arg[0] == '-' && arg[1] != '-') throw UsageError("unknown option '" + arg + "' (see --help)");
    if (arg.rfind("--", 0) != 0) {
      if (command) throw UsageError("unexpected argument '" + arg + "' (the command is already '" + *command + "')");
      if (!Subcommands().count(arg)) {
        throw UsageError("unknown command '" + arg + "' (expected inverse, forward, max-twist, region or info)");
      }
      command = arg;
      continue;
    }
    const std::size_t eq = arg.find('=');
    const std::string name = arg.substr(0, eq);
    if (kFlagOptions.count(name)) {
      if (eq != std::string::npos) throw UsageError("option " + name + " takes no value (got '" + arg + "')");
      if (name == "--json") o.json = true;
      if (name == "--help") o.help = true;
      continue;
    }
    if (!kValueOptions.count(name)) throw UsageError("unknown option '" + name + "' (see --help)");
    std::string value;
    if (eq != std::string::npos) {
      value = arg.substr(eq + 1);
    } else {
      // A value may be negative ("-0.5"), but never another option.
      if (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0) throw UsageError("option " + name + " needs a value");
      value = args[++i];
    }
    if (value.empty()) throw UsageError("option " + name + " needs a value");
    if (!values.emplace(name, value).second) throw UsageError("option " + name + " given twice");
  }
  if (o.help) return o;
  if (!command) throw UsageError("missing command: inverse, forward, max-twist, region or info (see --help)");

  const SubcommandInfo& info = Subcommands().at(*command);
  o.subcommand = info.subcommand;
  for (const auto& [name, value] : values) {
    if (name != "--config" && !info.options.count(name)) {
      throw UsageError("option " + name + " does not apply to '" + *command + "'");
    }
  }
  auto number = [&](const char* name, double& out) {
    if (const auto it = values.find(name); it != values.end()) out = ParseFiniteNumber(name, it->second);
  };
  if (const auto it = values.find("--config"); it != values.end()) o.config_path = it->second;
  number("--vx", o.vx_m_s);
  number("--vy", o.vy_m_s);
  number("--wz", o.wz_rad_s);
  if (const auto it = values.find("--frame"); it != values.end()) {
    if (it->second == "body") o.frame = Frame::kBody;
    else if (it->second == "world") o.frame = Frame::kWorld;
    else throw UsageError("--frame: must be body or world (got '" + it->second + "')");
  }
  if (const auto it = values.find("--theta"); it != values.end()) {
    if (o.frame != Frame::kWorld) throw UsageError("--theta applies only with --frame world");
    o.theta_rad = ParseFiniteNumber("--theta", it->second);
  } else if (o.frame == Frame::kWorld) {
    throw UsageError("--frame world needs --theta RAD (the chassis heading in the world frame)");
  }
  if (o.subcommand == Subcommand::kForward) {
    const auto it = values.find("--wheels");
    if (it == values.end()) throw UsageError("forward needs --wheels u1,u2,... (rad/s, one per wheel in config order)");
    o.wheel_speed_rad_s = ParseNumberList("--wheels", it->second);
  }
  return o;
}

const char* UsageText() {
  return R"(usage: mecanum-kin [--config FILE] [--json] COMMAND [OPTIONS]

Answers the two kinematic questions of an omnidirectional base from its config
file, without starting the controller. FILE defaults to config/paper_mecanum.json
(relative to the working directory). Units: m, s, rad; wheel speeds in rad/s.
Body frame B: x forward, y left, yaw counter-clockwise positive.

commands:
  inverse   --vx M_S --vy M_S --wz RAD_S [--frame body|world --theta RAD]
            wheel speeds for a chassis twist (paper eq. 13/14), then the same
            speeds scaled by one factor k so that no wheel exceeds its limit;
            names the limiting wheel. --frame world reads (vx, vy) in the world
            frame at heading --theta.
  forward   --wheels U1,U2,...
            least-squares body twist for measured wheel speeds (config order)
            and the residual u - H(0) V_b (non-zero: the wheels disagree, slip).
  max-twist --vx --vy --wz
            largest k such that k * (wz, vx, vy) respects every wheel limit,
            the twist itself and the wheels that bind.
  region    --wz RAD_S
            the feasible (vx, vy) polygon at this yaw rate, vertices
            counter-clockwise.
  info      H(0), F = H(0)^+, the rank and the wheels.

options:
  --config FILE   robot config (JSON)
  --json          print one JSON object instead of tables
  --help, -h      this text

exit status: 0 ok, 1 invalid config, 2 usage error.
)";
}

}  // namespace mecanumd::cli
