// libFuzzer target: the config loader (ConfigFromJson on the JSON text, as
// LoadConfigFile parses it) and the live patch (ApplyConfigPatch of the same
// JSON onto the paper preset, as PATCH /api/v1/config applies it).
//
// Asserts: the only exception is ConfigError, with a JSON path starting with
// '/' and a rule; a config that loads round-trips through ConfigToJson and
// ConfigFromJson unchanged and can be started (drive and control loop build);
// a patch that applies yields a config that loads again, and a patch reported
// as live-only leaves every start-only field as it was.

#include "tests/fuzz/fuzz_support.hpp"

#include <nlohmann/json.hpp>

namespace {

using mecanumd::ConfigError;
using mecanumd::RobotConfig;
using nlohmann::json;

void CheckConfigError(const ConfigError& e, const std::string& source, const char* where) {
  FUZZ_CHECK(!e.path().empty() && e.path().front() == '/', std::string(where) + ": path \"" + e.path() + "\" (" + e.what() + ")");
  FUZZ_CHECK(!e.rule().empty(), std::string(where) + ": empty rule at " + e.path());
  // what() is a C string: a field name holding \u0000 ends it early, nothing worse.
  const std::string expected = source + ": " + e.path() + ": " + e.rule();
  FUZZ_CHECK(std::string(e.what()) == std::string(expected.c_str()), std::string(where) + ": what() is " + e.what());
}

// The config as the file would hold it again: ConfigToJson masks the token.
void CheckRoundTrip(const RobotConfig& c, const char* where) {
  const json j = mecanumd::ConfigToJson(c);
  RobotConfig again;
  try {
    again = mecanumd::ConfigFromJson(j, "roundtrip");
  } catch (const ConfigError& e) {
    FUZZ_CHECK(false, std::string(where) + ": the effective config does not load again: " + e.what());
  }
  again.server.token = c.server.token;
  FUZZ_CHECK(again == c, std::string(where) + ": the config changed in a round trip: " + j.dump() + " vs " + mecanumd::ConfigToJson(again).dump());
}

// A config that validates must also start: the drive and the loop accept it.
void CheckStarts(const RobotConfig& c) {
  RobotConfig stepping = c;
  stepping.loop.realtime.enabled = false;
  mecanumd::ControlLoop loop(stepping, mecanumd::MakeDrive(stepping));
}

// Everything but the live fields (per-wheel speed and accel limits, /limits, /description).
RobotConfig StartOnlyPart(RobotConfig c) {
  for (auto& w : c.wheels) w.max_wheel_speed_rad_s = 0.0;
  c.wheel_limits.assign(c.wheel_limits.size(), {});
  c.limits = {};
  c.description.clear();
  return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The parser LoadConfigFile uses, without exceptions: invalid JSON is the
  // loader's "/" error, not what this target explores.
  const json j = json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;

  try {
    const RobotConfig c = mecanumd::ConfigFromJson(j, "fuzz.json");
    CheckRoundTrip(c, "ConfigFromJson");
    CheckStarts(c);
  } catch (const ConfigError& e) {
    CheckConfigError(e, "fuzz.json", "ConfigFromJson");
  }

  const RobotConfig& paper = mecanumd::fuzz::PaperConfig();
  std::string start_only = "unset";
  try {
    const RobotConfig next = mecanumd::ApplyConfigPatch(paper, j, &start_only);
    CheckRoundTrip(next, "ApplyConfigPatch");
    if (start_only.empty()) {
      FUZZ_CHECK(StartOnlyPart(next) == StartOnlyPart(paper), "a patch reported as live-only changed a start-only field");
    } else {
      FUZZ_CHECK(start_only.front() == '/', "start-only field \"" + start_only + "\" is not a JSON path");
    }
  } catch (const ConfigError& e) {
    CheckConfigError(e, "patch", "ApplyConfigPatch");
  }
  return 0;
}
