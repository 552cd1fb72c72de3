// RobotConfig <-> JSON (core/config/config_json.hpp): load, validate, dump, patch.

#include "core/config/config_json.hpp"

#include "core/kinematics/kinematics.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <unistd.h>
#include <vector>

namespace mecanumd {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

#ifndef MECANUMD_SOURCE_DIR
#error "MECANUMD_SOURCE_DIR must name the source tree (set by tests/core/config/CMakeLists.txt)"
#endif

std::filesystem::path ConfigDir() { return std::filesystem::path(MECANUMD_SOURCE_DIR) / "config"; }

std::vector<std::string> AllPresetPaths() {
  std::vector<std::string> paths;
  for (const auto& e : std::filesystem::directory_iterator(ConfigDir())) {
    if (e.path().extension() == ".json") paths.push_back(e.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

json PaperJson() {
  std::ifstream in(ConfigDir() / "paper_mecanum.json");
  return json::parse(in);
}

// The ConfigError thrown by ConfigFromJson(j, source); fails the test if none.
ConfigError ErrorOf(const json& j, const std::string& source = "config/x.json") {
  try {
    (void)ConfigFromJson(j, source);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << j.dump();
  return ConfigError("", "", "");
}

// A scratch file that removes itself.
class TempFile {
 public:
  explicit TempFile(const std::string& contents)
      : path_(std::filesystem::temp_directory_path() /
              ("mecanumd_config_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) + ".json")) {
    std::ofstream(path_) << contents;
  }
  ~TempFile() { std::filesystem::remove(path_); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  [[nodiscard]] std::string path() const { return path_.string(); }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

TEST(ConfigLoader, LoadsEveryPresetIntoAValidKinematics) {
  const std::vector<std::string> presets = AllPresetPaths();
  ASSERT_GE(presets.size(), 3U);
  for (const std::string& path : presets) {
    SCOPED_TRACE(path);
    const RobotConfig c = LoadConfigFile(path);
    EXPECT_FALSE(c.name.empty());
    EXPECT_EQ(c.wheel_limits.size(), c.wheels.size());
    EXPECT_NO_THROW(ChassisKinematics{c.wheels});
  }
}

TEST(ConfigLoader, ConvertsDegreesToRadiansOnce) {
  const RobotConfig c = ConfigFromJson(PaperJson(), "paper");
  EXPECT_DOUBLE_EQ(c.wheels[0].gamma_rad, -std::numbers::pi / 4);
  EXPECT_DOUBLE_EQ(c.wheels[1].gamma_rad, std::numbers::pi / 4);
  EXPECT_EQ(c.wheels[0].beta_rad, 0.0);
  EXPECT_EQ(c.wheel_limits[0].max_accel_rad_s2, 60.0);
  EXPECT_EQ(c.limits.stop_decel_rad_s2, 120.0);
}

TEST(ConfigLoader, RejectsGammaOutOfRangeNamingFilePathAndRule) {
  json j = PaperJson();
  j["wheels"][2]["gamma_deg"] = 91;
  const ConfigError e = ErrorOf(j);
  EXPECT_STREQ(e.what(), "config/x.json: /wheels/2/gamma_deg: must be between -89 and 89 (got 91)");
  EXPECT_EQ(e.path(), "/wheels/2/gamma_deg");
  EXPECT_EQ(e.rule(), "must be between -89 and 89 (got 91)");
}

TEST(ConfigLoader, RejectsUnknownFieldsAtEveryLevel) {
  json top = PaperJson();
  top["colour"] = "red";
  EXPECT_STREQ(ErrorOf(top).what(), "config/x.json: /colour: unknown field");

  json wheel = PaperJson();
  wheel["wheels"][1]["gama_deg"] = 45;  // a typo must not be silently ignored
  EXPECT_STREQ(ErrorOf(wheel).what(), "config/x.json: /wheels/1/gama_deg: unknown field");

  json nested = PaperJson();
  nested["loop"]["realtime"]["nice"] = 5;
  EXPECT_STREQ(ErrorOf(nested).what(), "config/x.json: /loop/realtime/nice: unknown field");
}

TEST(ConfigLoader, RejectsMissingRequiredWheelField) {
  json j = PaperJson();
  j["wheels"][0].erase("radius_m");
  EXPECT_STREQ(ErrorOf(j).what(), "config/x.json: /wheels/0/radius_m: is required");
  json k = PaperJson();
  k.erase("wheels");
  EXPECT_STREQ(ErrorOf(k).what(), "config/x.json: /wheels: is required");
}

TEST(ConfigLoader, RejectsWrongTypesQuotingTheValue) {
  json j = PaperJson();
  j["wheels"][3]["x_m"] = "abc";
  EXPECT_STREQ(ErrorOf(j).what(), "config/x.json: /wheels/3/x_m: must be a number (got \"abc\")");
  json k = PaperJson();
  k["loop"]["realtime"]["priority"] = 80.5;
  EXPECT_STREQ(ErrorOf(k).what(), "config/x.json: /loop/realtime/priority: must be an integer (got 80.5)");
}

TEST(ConfigLoader, RejectsZeroRadiusWithAnOpenLowerBound) {
  json j = PaperJson();
  j["wheels"][1]["radius_m"] = 0;
  // 0 is excluded: the rule must not read "between 0 and 10".
  EXPECT_STREQ(ErrorOf(j).what(), "config/x.json: /wheels/1/radius_m: must be > 0 and <= 10 (got 0)");
  json k = PaperJson();
  k["wheels"][0]["max_wheel_speed_rad_s"] = -3;
  EXPECT_STREQ(ErrorOf(k).what(), "config/x.json: /wheels/0/max_wheel_speed_rad_s: must be > 0 and <= 100000 (got -3)");
}

TEST(ConfigLoader, RejectsRank2LayoutNamingTheRank) {
  json j = PaperJson();
  for (auto& w : j["wheels"]) w["gamma_deg"] = 0;  // beta = 0 too: every wheel drives along x
  const ConfigError e = ErrorOf(j);
  EXPECT_EQ(e.path(), "/wheels");
  EXPECT_THAT(e.what(), StartsWith("config/x.json: /wheels: H(0) has rank 2, needs 3"));
}

TEST(ConfigLoader, RejectsDuplicateWheelNamesNamingTheWheel) {
  json j = PaperJson();
  j["wheels"][3]["name"] = "front_left";
  const ConfigError e = ErrorOf(j);
  EXPECT_EQ(e.path(), "/wheels/3/name");
  EXPECT_THAT(e.what(), HasSubstr("must be unique"));
  EXPECT_THAT(e.what(), HasSubstr("\"front_left\""));
}

TEST(ConfigLoader, RejectsTooFewWheelsGivingTheCount) {
  json j = PaperJson();
  j["wheels"].erase(2);
  j["wheels"].erase(2);
  EXPECT_STREQ(ErrorOf(j).what(), "config/x.json: /wheels: must list between 3 and 8 wheels (got 2)");
}

TEST(ConfigLoader, RejectsEqualPorts) {
  json j = PaperJson();
  j["server"] = {{"port", 9000}, {"ws_port", 9000}};
  EXPECT_STREQ(ErrorOf(j).what(), "config/x.json: /server/ws_port: must differ from /server/port (both 9000)");
}

TEST(ConfigLoader, RejectsUnknownLogLevel) {
  json j = PaperJson();
  j["server"] = {{"log_level", "loud"}};
  EXPECT_THAT(ErrorOf(j).what(), HasSubstr("/server/log_level: must be one of"));
}

TEST(ConfigLoader, ReadsScriptedSimFaultsResolvingTheWheelName) {
  json j = PaperJson();
  j["drive"]["sim"]["faults"] = json::array({{{"wheel", "rear_right"}, {"fault", "drive_error"}, {"at_s", 1.5}},
                                             {{"wheel", "front_left"}, {"fault", "stalled"}, {"at_s", 0}, {"persistent", true}},
                                             {{"wheel", "rear_left"}, {"fault", "encoder_frozen"}, {"at_s", 2}}});
  const RobotConfig c = ConfigFromJson(j, "x");
  ASSERT_EQ(c.drive.sim.faults.size(), 3U);
  EXPECT_EQ(c.drive.sim.faults[0], (SimScriptedFault{WheelIndex{2}, DriveFault::kDriveError, 1.5, false}));
  EXPECT_EQ(c.drive.sim.faults[1], (SimScriptedFault{WheelIndex{0}, DriveFault::kStalled, 0.0, true}));
  EXPECT_EQ(c.drive.sim.faults[2], (SimScriptedFault{WheelIndex{3}, DriveFault::kEncoderFrozen, 2.0, false}));
  EXPECT_TRUE(ConfigFromJson(PaperJson(), "x").drive.sim.faults.empty());
}

TEST(ConfigToJson, RoundTripsScriptedSimFaultsByWheelName) {
  json j = PaperJson();
  j["drive"]["sim"]["faults"] = json::array({{{"wheel", "front_right"}, {"fault", "encoder_frozen"}, {"at_s", 0.25}, {"persistent", true}}});
  const RobotConfig c = ConfigFromJson(j, "x");
  const json dumped = ConfigToJson(c);
  EXPECT_EQ(dumped["drive"]["sim"]["faults"],
            json::array({{{"wheel", "front_right"}, {"fault", "encoder_frozen"}, {"at_s", 0.25}, {"persistent", true}}}));
  EXPECT_EQ(ConfigFromJson(dumped, "dumped"), c);
  EXPECT_FALSE(ConfigToJson(ConfigFromJson(PaperJson(), "x"))["drive"]["sim"].contains("faults"));
}

TEST(ConfigLoader, ReadsFeedbackCorruptionsAsScriptedFaults) {
  json j = PaperJson();
  j["drive"]["sim"]["faults"] = json::array({{{"wheel", "rear_right"}, {"fault", "nan_speed"}, {"at_s", 1}}});
  const RobotConfig c = ConfigFromJson(j, "x");
  ASSERT_EQ(c.drive.sim.faults.size(), 1U);
  EXPECT_EQ(c.drive.sim.faults[0].corruption, SimFeedbackCorruption::kNanSpeed);
  EXPECT_EQ(c.drive.sim.faults[0].fault, DriveFault::kNone);
  EXPECT_EQ(ConfigToJson(c)["drive"]["sim"]["faults"][0]["fault"], "nan_speed");  // round trip
}

TEST(ConfigLoader, ReadsAndChecksTheAllowLists) {
  json j = PaperJson();
  j["server"]["allowed_hosts"] = json::array({"robot.lan", "Robot-2"});
  j["server"]["allowed_origins"] = json::array({"https://ops.example", "http://10.0.0.2:3000", "http://[::1]:8080"});
  const RobotConfig c = ConfigFromJson(j, "x");
  EXPECT_EQ(c.server.allowed_hosts, (std::vector<std::string>{"robot.lan", "Robot-2"}));
  EXPECT_EQ(c.server.allowed_origins.size(), 3U);
  EXPECT_EQ(ConfigToJson(c)["server"]["allowed_origins"][1], "http://10.0.0.2:3000");

  json bad_host = PaperJson();
  bad_host["server"]["allowed_hosts"] = json::array({"ok", "http://robot"});
  EXPECT_EQ(std::string(ErrorOf(bad_host).what()).rfind("config/x.json: /server/allowed_hosts/1: must be a host name", 0), 0U)
      << ErrorOf(bad_host).what();
  json bad_origin = PaperJson();
  for (const char* origin : {"robot.lan", "https://ops.example/", "ftp://x", "http://x:0", "http://x:99999", "http://"}) {
    bad_origin["server"]["allowed_origins"] = json::array({origin});
    EXPECT_EQ(std::string(ErrorOf(bad_origin).what()).rfind("config/x.json: /server/allowed_origins/0: must be an origin", 0), 0U)
        << origin << ": " << ErrorOf(bad_origin).what();
  }
  json not_array = PaperJson();
  not_array["server"]["allowed_hosts"] = "robot.lan";
  EXPECT_STREQ(ErrorOf(not_array).what(), "config/x.json: /server/allowed_hosts: must be an array of strings (got \"robot.lan\")");
}

TEST(ConfigLoader, RejectsBadScriptedSimFaultsNamingThePath) {
  const auto error_with = [](const json& fault) {
    json j = PaperJson();
    j["drive"]["sim"]["faults"] = json::array({{{"wheel", "front_left"}, {"fault", "stalled"}, {"at_s", 1}}, fault});
    return std::string(ErrorOf(j).what());
  };
  EXPECT_EQ(error_with({{"wheel", "x"}, {"fault", "stalled"}, {"at_s", 1}}),
            "config/x.json: /drive/sim/faults/1/wheel: must name a wheel (front_left, front_right, rear_right, rear_left) "
            "(got \"x\")");
  EXPECT_EQ(error_with({{"wheel", "rear_left"}, {"fault", "on_fire"}, {"at_s", 1}}),
            "config/x.json: /drive/sim/faults/1/fault: must be one of drive_error, stalled, encoder_frozen, nan_speed, "
            "impossible_speed, nan_position (got \"on_fire\")");
  EXPECT_EQ(error_with({{"wheel", "rear_left"}, {"fault", "stalled"}, {"at_s", -0.5}}),
            "config/x.json: /drive/sim/faults/1/at_s: must be >= 0 (got -0.5)");
  EXPECT_EQ(error_with({{"wheel", "rear_left"}, {"fault", "stalled"}}), "config/x.json: /drive/sim/faults/1/at_s: is required");
  EXPECT_EQ(error_with({{"wheel", "rear_left"}, {"fault", "stalled"}, {"at_s", 1}, {"when", 2}}),
            "config/x.json: /drive/sim/faults/1/when: unknown field");
  json not_array = PaperJson();
  not_array["drive"]["sim"]["faults"] = {{"wheel", "front_left"}};
  EXPECT_THAT(ErrorOf(not_array).what(), HasSubstr("/drive/sim/faults: must be an array"));
}

TEST(ConfigLoader, ReadsInvertedSimWheelsByNameAndRoundTripsThem) {
  json j = PaperJson();
  j["drive"]["sim"]["inverted_wheels"] = json::array({"rear_left", "front_right"});
  const RobotConfig c = ConfigFromJson(j, "x");
  EXPECT_EQ(c.drive.sim.inverted_wheels, (std::vector<WheelIndex>{WheelIndex{3}, WheelIndex{1}}));
  const json dumped = ConfigToJson(c);
  EXPECT_EQ(dumped["drive"]["sim"]["inverted_wheels"], json::array({"rear_left", "front_right"}));
  EXPECT_EQ(ConfigFromJson(dumped, "dumped"), c);
  EXPECT_FALSE(ConfigToJson(ConfigFromJson(PaperJson(), "x"))["drive"]["sim"].contains("inverted_wheels"));
}

TEST(ConfigLoader, RejectsBadInvertedSimWheelsNamingThePath) {
  const auto error_with = [](const json& inverted) {
    json j = PaperJson();
    j["drive"]["sim"]["inverted_wheels"] = inverted;
    return std::string(ErrorOf(j).what());
  };
  EXPECT_EQ(error_with(json::array({"front_left", "middle"})),
            "config/x.json: /drive/sim/inverted_wheels/1: must name a wheel (front_left, front_right, rear_right, rear_left) "
            "(got \"middle\")");
  EXPECT_EQ(error_with(json::array({2})), "config/x.json: /drive/sim/inverted_wheels/0: must be a wheel name (a string) (got 2)");
  EXPECT_EQ(error_with(json::array({"rear_left", "rear_left"})),
            "config/x.json: /drive/sim/inverted_wheels/1: names a wheel already listed (got \"rear_left\")");
  EXPECT_EQ(error_with("rear_left"), "config/x.json: /drive/sim/inverted_wheels: must be an array of wheel names (got \"rear_left\")");
}

TEST(LoadConfigFile, NamesTheFileInEveryError) {
  json j = PaperJson();
  j["wheels"][0]["beta_deg"] = 400;
  const TempFile f(j.dump());
  try {
    (void)LoadConfigFile(f.path());
    FAIL() << "accepted beta_deg 400";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), f.path() + ": /wheels/0/beta_deg: must be between -360 and 360 (got 400)");
  }
}

TEST(LoadConfigFile, MissingFileIsAConfigError) {
  EXPECT_THROW((void)LoadConfigFile("/nonexistent/robot.json"), ConfigError);
  try {
    (void)LoadConfigFile("/nonexistent/robot.json");
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/robot.json: /: cannot open the file for reading");
  }
}

TEST(LoadConfigFile, InvalidJsonIsAConfigError) {
  const TempFile f("{\"name\": ");
  try {
    (void)LoadConfigFile(f.path());
    FAIL() << "accepted truncated JSON";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), StartsWith(f.path() + ": /: invalid JSON: "));
  }
}

TEST(LoadConfigFile, NumberTooLargeForADoubleIsAConfigError) {
  // nlohmann reports 1e400 as out_of_range, not parse_error: it must still be a ConfigError.
  std::string text = PaperJson().dump();
  text.replace(text.find("\"radius_m\":0.05"), 15, "\"radius_m\":1e400");
  const TempFile f(text);
  try {
    (void)LoadConfigFile(f.path());
    FAIL() << "accepted 1e400";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), StartsWith(f.path() + ": /: invalid JSON: "));
    EXPECT_THAT(e.what(), HasSubstr("1e400"));
  }
}

TEST(ConfigToJson, RoundTripsThroughConfigFromJsonForEveryPreset) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const RobotConfig c = LoadConfigFile(path);
    const json dumped = ConfigToJson(c);
    const RobotConfig back = ConfigFromJson(dumped, "dumped");
    EXPECT_EQ(back, c);
    EXPECT_EQ(ConfigToJson(back), dumped);
  }
}

TEST(ConfigToJson, FillsDefaultsForOmittedSections) {
  const RobotConfig c = LoadConfigFile((ConfigDir() / "kiwi_omni.json").string());
  const json j = ConfigToJson(c);
  EXPECT_EQ(j["loop"]["rate_hz"], 1000.0);
  EXPECT_EQ(j["server"]["bind"], "127.0.0.1");
  EXPECT_EQ(j["wheels"].size(), 3U);
  EXPECT_EQ(j["wheels"][1]["name"], "rear_left");
}

TEST(ConfigToJson, NeverEchoesTheToken) {
  json j = PaperJson();
  j["server"] = {{"token", "s3cret"}};
  const RobotConfig c = ConfigFromJson(j, "t");
  ASSERT_EQ(c.server.token, "s3cret");
  EXPECT_EQ(ConfigToJson(c)["server"]["token"], "***");
  EXPECT_EQ(ConfigToJson(c).dump().find("s3cret"), std::string::npos);
}

TEST(ApplyConfigPatch, ChangesASpeedLimitLive) {
  const RobotConfig current = ConfigFromJson(PaperJson(), "paper");
  std::string start_only = "not cleared";
  const json patch = {{"wheels", {{{"max_wheel_speed_rad_s", 20}}, json::object(), json::object(), json::object()}}};
  const RobotConfig next = ApplyConfigPatch(current, patch, &start_only);
  EXPECT_EQ(next.wheels[0].max_wheel_speed_rad_s, 20.0);
  EXPECT_EQ(next.wheels[1].max_wheel_speed_rad_s, 30.0);
  EXPECT_EQ(start_only, "");  // applies live
  EXPECT_EQ(ChassisKinematics(next.wheels).max_wheel_speed_rad_s()[0], 20.0);
}

TEST(ApplyConfigPatch, ChangesMotionLimitsLive) {
  const RobotConfig current = ConfigFromJson(PaperJson(), "paper");
  std::string start_only;
  const RobotConfig next = ApplyConfigPatch(current, {{"limits", {{"watchdog_s", 0.2}}}}, &start_only);
  EXPECT_EQ(next.limits.watchdog_s, 0.2);
  EXPECT_EQ(next.limits.stop_decel_rad_s2, current.limits.stop_decel_rad_s2);
  EXPECT_EQ(start_only, "");
}

TEST(ApplyConfigPatch, ReportsAGeometryChangeAsStartOnly) {
  const RobotConfig current = ConfigFromJson(PaperJson(), "paper");
  std::string start_only;
  const json patch = {{"wheels", {{{"x_m", 0.3}}, json::object(), json::object(), json::object()}}};
  const RobotConfig next = ApplyConfigPatch(current, patch, &start_only);
  EXPECT_EQ(next.wheels[0].x_m, 0.3);
  EXPECT_EQ(start_only, "/wheels/0/x_m");
}

TEST(ApplyConfigPatch, ReportsALoopRateChangeAsStartOnly) {
  const RobotConfig current = ConfigFromJson(PaperJson(), "paper");
  std::string start_only;
  (void)ApplyConfigPatch(current, {{"loop", {{"rate_hz", 500}}}}, &start_only);
  EXPECT_EQ(start_only, "/loop/rate_hz");
}

TEST(ApplyConfigPatch, InvalidPatchThrowsNamingPathAndRule) {
  const RobotConfig current = ConfigFromJson(PaperJson(), "paper");
  std::string start_only;
  const json patch = {{"wheels", {json::object(), json::object(), {{"gamma_deg", 91}}, json::object()}}};
  try {
    (void)ApplyConfigPatch(current, patch, &start_only);
    FAIL() << "accepted gamma 91";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "patch: /wheels/2/gamma_deg: must be between -89 and 89 (got 91)");
  }
  EXPECT_THROW((void)ApplyConfigPatch(current, {{"limits", {{"watchdog_s", -1}}}}, &start_only), ConfigError);
  EXPECT_THROW((void)ApplyConfigPatch(current, {{"bogus", 1}}, &start_only), ConfigError);
  EXPECT_THROW((void)ApplyConfigPatch(current, json::array(), &start_only), ConfigError);
}

TEST(ApplyConfigPatch, RefusesAWheelListOfTheWrongLength) {
  const RobotConfig current = ConfigFromJson(PaperJson(), "paper");
  try {
    (void)ApplyConfigPatch(current, {{"wheels", {json::object()}}}, nullptr);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "patch: /wheels: must list all 4 wheels, in config order (got 1)");
  }
}

TEST(ApplyConfigPatch, KeepsTheTokenUnlessThePatchNamesIt) {
  json j = PaperJson();
  j["server"] = {{"token", "s3cret"}};
  const RobotConfig current = ConfigFromJson(j, "t");
  std::string start_only;
  const RobotConfig same = ApplyConfigPatch(current, {{"limits", {{"watchdog_s", 0.3}}}}, &start_only);
  EXPECT_EQ(same.server.token, "s3cret");
  const RobotConfig changed = ApplyConfigPatch(current, {{"server", {{"token", "n3w"}}}}, &start_only);
  EXPECT_EQ(changed.server.token, "n3w");
  EXPECT_EQ(start_only, "/server/token");
}

TEST(ConfigLoader, FleetIsOffByDefaultAndReadsItsSection) {
  const RobotConfig off = ConfigFromJson(PaperJson(), "x");
  EXPECT_FALSE(off.fleet.enabled);
  json j = PaperJson();
  j["fleet"] = {{"enabled", true},           {"broker", "mqtts://broker.example:8883"}, {"serial_number", "robot_7.a:b-c"},
                {"map_id", "hall 2"},         {"username", "agv"},                       {"visualization_hz", 5},
                {"keepalive_s", 20},          {"deviation_xy_m", 0.1}};
  const RobotConfig c = ConfigFromJson(j, "x");
  EXPECT_TRUE(c.fleet.enabled);
  EXPECT_EQ(c.fleet.broker, "mqtts://broker.example:8883");
  EXPECT_EQ(c.fleet.serial_number, "robot_7.a:b-c");
  EXPECT_EQ(c.fleet.username, std::optional<std::string>("agv"));
  EXPECT_EQ(c.fleet.keepalive_s, 20);
  // Round trip through the effective config.
  EXPECT_EQ(ConfigFromJson(ConfigToJson(c), "x").fleet, c.fleet);
}

TEST(ConfigLoader, FleetErrorsNameTheFieldAndTheRule) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"serial_number", "a/b"}}, "/fleet/serial_number: may hold only"},
      {{{"manufacturer", ""}}, "/fleet/manufacturer: must not be empty"},
      {{{"broker", "tcp://x"}}, "/fleet/broker: must be mqtt://"},
      {{{"keepalive_s", 2}}, "/fleet/keepalive_s: must be between 5 and 600"},
      {{{"reconnect_min_s", 10}, {"reconnect_max_s", 5}}, "/fleet/reconnect_max_s: must be >= reconnect_min_s"},
      {{{"password", "secret"}}, "/fleet/password: unknown field"},
  };
  for (const auto& [section, message] : cases) {
    json j = PaperJson();
    j["fleet"] = section;
    EXPECT_THAT(ErrorOf(j).what(), HasSubstr(message)) << section.dump();
  }
}

}  // namespace
}  // namespace mecanumd
