// mecanum-kin (cli/): runs the real binary for every preset and every command,
// parses --json with nlohmann, and checks the error cases' one-line messages
// and exit statuses (0 ok, 1 config, 2 usage).

#include "core/config/config_json.hpp"
#include "core/kinematics/kinematics.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifndef MECANUM_KIN_PATH
#error "MECANUM_KIN_PATH must name the mecanum-kin binary (set by tests/cli/CMakeLists.txt)"
#endif
#ifndef MECANUMD_SOURCE_DIR
#error "MECANUMD_SOURCE_DIR must name the source tree (set by tests/cli/CMakeLists.txt)"
#endif

namespace mecanumd {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSourceDir = MECANUMD_SOURCE_DIR;

std::vector<std::string> AllPresetPaths() {
  std::vector<std::string> paths;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(kSourceDir) / "config")) {
    if (e.path().extension() == ".json") paths.push_back(e.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// A per-process scratch directory, removed when the test program exits.
std::filesystem::path ScratchDir() {
  struct Dir {
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("mecanum_kin_test_" + std::to_string(::getpid()));
    Dir() { std::filesystem::create_directories(path); }
    ~Dir() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Dir dir;
  return dir.path;
}

struct RunResult {
  int status{-1};
  std::string out;
  std::string err;
  [[nodiscard]] std::vector<std::string> ErrLines() const {
    std::vector<std::string> lines;
    std::istringstream is(err);
    for (std::string line; std::getline(is, line);) lines.push_back(line);
    return lines;
  }
};

// Runs mecanum-kin with `args` in `cwd` (the source tree by default, so the
// default config path resolves).
RunResult RunKin(const std::vector<std::string>& args, const std::string& cwd = kSourceDir) {
  static int counter = 0;
  const std::filesystem::path err_path = ScratchDir() / ("stderr_" + std::to_string(counter++));
  std::string cmd = "cd " + Quote(cwd) + " && " + Quote(MECANUM_KIN_PATH);
  for (const std::string& a : args) cmd += " " + Quote(a);
  cmd += " 2>" + Quote(err_path.string());
  RunResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) {
    ADD_FAILURE() << "popen failed: " << cmd;
    return r;
  }
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int raw = ::pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream in(err_path);
  r.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  std::filesystem::remove(err_path);
  return r;
}

// Runs with --json, expects success and returns the parsed object.
json RunJson(std::vector<std::string> args) {
  args.insert(args.begin(), "--json");
  const RunResult r = RunKin(args);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  try {
    return json::parse(r.out);
  } catch (const json::exception& e) {
    ADD_FAILURE() << "not JSON: " << e.what() << "\n" << r.out;
    return json::object();
  }
}

// An error: exactly one line on stderr, starting "mecanum-kin: ", nothing on stdout.
void ExpectOneLineError(const RunResult& r, int status, const std::string& must_contain) {
  EXPECT_EQ(r.status, status);
  EXPECT_EQ(r.out, "");
  const std::vector<std::string> lines = r.ErrLines();
  ASSERT_EQ(lines.size(), 1U) << r.err;
  EXPECT_THAT(lines[0], StartsWith("mecanum-kin: "));
  EXPECT_THAT(lines[0], HasSubstr(must_contain));
  EXPECT_FALSE(r.err.empty() || r.err.back() != '\n') << "the line ends with a newline";
}

std::vector<std::string> Names(const json& wheels) {
  std::vector<std::string> names;
  for (const auto& w : wheels) names.push_back(w["name"]);
  return names;
}

std::vector<std::string> ConfigNames(const RobotConfig& c) {
  std::vector<std::string> names;
  for (const auto& w : c.wheels) names.push_back(w.name);
  return names;
}

TEST(MecanumKinInfo, PrintsHFRankAndWheelsForEveryPreset) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const RobotConfig config = LoadConfigFile(path);
    const ChassisKinematics kin(config.wheels);
    const json j = RunJson({"--config", path, "info"});
    EXPECT_EQ(j["robot"], config.name);
    EXPECT_EQ(j["rank"], 3);
    EXPECT_EQ(Names(j["wheels"]), ConfigNames(config));
    ASSERT_EQ(j["H"].size(), kin.wheel_count());
    ASSERT_EQ(j["F"].size(), 3U);
    for (std::size_t i = 0; i < kin.wheel_count(); ++i) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(j["H"][i][c].get<double>(), kin.H()(static_cast<Eigen::Index>(i), c), 1e-12);
        EXPECT_NEAR(j["F"][c][i].get<double>(), kin.F()(c, static_cast<Eigen::Index>(i)), 1e-12);
      }
    }
    const RunResult human = RunKin({"--config", path, "info"});
    EXPECT_EQ(human.status, 0);
    EXPECT_THAT(human.out, HasSubstr("rank 3"));
    EXPECT_THAT(human.out, HasSubstr("H(0)"));
    for (const auto& w : config.wheels) EXPECT_THAT(human.out, HasSubstr(w.name));
  }
}

TEST(MecanumKinInfo, PaperPresetPrintsEquation27Numbers) {
  const json j = RunJson({"info"});  // default config: config/paper_mecanum.json
  EXPECT_EQ(j["config"], "config/paper_mecanum.json");
  // 1/r = 20, (l + w)/r = 9.
  const std::vector<std::vector<double>> eq27 = {{-9, 20, -20}, {9, 20, 20}, {9, 20, -20}, {-9, 20, 20}};
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t c = 0; c < 3; ++c) EXPECT_NEAR(j["H"][i][c].get<double>(), eq27[i][c], 1e-12);
  }
}

TEST(MecanumKinInverse, MatchesTheCoreOnEveryPresetInBothOutputForms) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const RobotConfig config = LoadConfigFile(path);
    const ChassisKinematics kin(config.wheels);
    const json j = RunJson({"--config", path, "inverse", "--vx", "0.2", "--vy", "-0.1", "--wz", "0.3"});
    const WheelVector u = kin.Inverse({0.3, 0.2, -0.1});
    EXPECT_EQ(Names(j["wheels"]), ConfigNames(config));
    for (std::size_t i = 0; i < kin.wheel_count(); ++i) {
      EXPECT_NEAR(j["wheels"][i]["raw_rad_s"].get<double>(), u[static_cast<Eigen::Index>(i)], 1e-12);
    }
    EXPECT_EQ(j["scale"], 1.0);
    EXPECT_TRUE(j["limiting_wheel"].is_null());

    const RunResult human = RunKin({"--config", path, "inverse", "--vx", "0.2", "--vy", "-0.1", "--wz", "0.3"});
    EXPECT_EQ(human.status, 0) << human.err;
    EXPECT_THAT(human.out, HasSubstr("raw_rad_s"));
    EXPECT_THAT(human.out, HasSubstr("no limiting wheel"));
    for (const auto& w : config.wheels) EXPECT_THAT(human.out, HasSubstr(w.name));
  }
}

TEST(MecanumKinInverse, SaturatesUniformlyAndNamesTheLimitingWheel) {
  const json j = RunJson({"inverse", "--vx", "1", "--vy", "0.5", "--wz", "1"});
  EXPECT_EQ(j["limiting_wheel"], "front_right");  // u = (1, 39, 19, 21) rad/s, limit 30
  EXPECT_NEAR(j["scale"].get<double>(), 30.0 / 39.0, 1e-15);
  EXPECT_NEAR(j["wheels"][1]["saturated_rad_s"].get<double>(), 30.0, 1e-12);
  EXPECT_NEAR(j["saturated"]["twist_B"]["vy_m_s"].get<double>(), 0.5 * 30.0 / 39.0, 1e-12);
  const RunResult human = RunKin({"inverse", "--vx", "1", "--vy", "0.5", "--wz", "1"});
  EXPECT_THAT(human.out, HasSubstr("limiting wheel: front_right"));
}

TEST(MecanumKinInverse, WorldFrameRotatesTheRequestByTheta) {
  // Facing world +y (theta = pi/2), world +x is the body's right: body vy = -1.
  const json world = RunJson({"inverse", "--vx", "1", "--vy", "0", "--wz", "0", "--frame", "world", "--theta", "1.5707963267948966"});
  const json body = RunJson({"inverse", "--vx", "0", "--vy", "-1", "--wz", "0"});
  EXPECT_EQ(world["frame"], "world");
  EXPECT_NEAR(world["request"]["twist_B"]["vy_m_s"].get<double>(), -1.0, 1e-15);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(world["wheels"][i]["raw_rad_s"].get<double>(), body["wheels"][i]["raw_rad_s"].get<double>(), 1e-12);
  }
  EXPECT_TRUE(world["saturated"].contains("twist_W"));
}

TEST(MecanumKinForward, RecoversTheTwistOnEveryPreset) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const ChassisKinematics kin(LoadConfigFile(path).wheels);
    const WheelVector u = kin.Inverse({0.4, -0.3, 0.25});
    std::ostringstream list;
    list.precision(17);
    for (Eigen::Index i = 0; i < u.size(); ++i) list << (i ? "," : "") << u[i];
    const json j = RunJson({"--config", path, "forward", "--wheels", list.str()});
    EXPECT_NEAR(j["twist_B"]["wz_rad_s"].get<double>(), 0.4, 1e-12);
    EXPECT_NEAR(j["twist_B"]["vx_m_s"].get<double>(), -0.3, 1e-12);
    EXPECT_NEAR(j["twist_B"]["vy_m_s"].get<double>(), 0.25, 1e-12);
    EXPECT_EQ(j["consistent"], true);
    EXPECT_LT(j["residual_norm_rad_s"].get<double>(), 1e-9);
    const RunResult human = RunKin({"--config", path, "forward", "--wheels", list.str()});
    EXPECT_EQ(human.status, 0) << human.err;
    EXPECT_THAT(human.out, HasSubstr("consistent"));
  }
}

TEST(MecanumKinForward, PaperInconsistentSetReportsTheResidual) {
  const json j = RunJson({"forward", "--wheels", "1,0,0,0"});
  EXPECT_EQ(j["consistent"], false);
  EXPECT_NEAR(j["residual_norm_rad_s"].get<double>(), 0.5, 1e-12);
  const std::vector<double> expected{0.25, 0.25, -0.25, -0.25};
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(j["wheels"][i]["residual_rad_s"].get<double>(), expected[i], 1e-12);
  EXPECT_THAT(RunKin({"forward", "--wheels", "1,0,0,0"}).out, HasSubstr("inconsistent"));
}

TEST(MecanumKinMaxTwist, IsTightOnEveryPreset) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const RobotConfig config = LoadConfigFile(path);
    const json j = RunJson({"--config", path, "max-twist", "--vx", "1", "--vy", "0.5", "--wz", "-0.2"});
    EXPECT_GT(j["scale"].get<double>(), 0.0);
    ASSERT_FALSE(j["limiting_wheels"].empty());
    double worst = 0.0;
    for (const auto& w : j["wheels"]) {
      worst = std::max(worst, std::abs(w["speed_rad_s"].get<double>()) / w["limit_rad_s"].get<double>());
    }
    EXPECT_NEAR(worst, 1.0, 1e-12);
    EXPECT_THAT(RunKin({"--config", path, "max-twist", "--vx", "1", "--vy", "0.5", "--wz", "-0.2"}).out,
                HasSubstr("binding wheels: "));
  }
}

TEST(MecanumKinMaxTwist, PaperForwardIsLimitTimesRadiusWithFourBindingWheels) {
  const json j = RunJson({"max-twist", "--vx", "1"});
  EXPECT_NEAR(j["scale"].get<double>(), 1.5, 1e-12);
  EXPECT_EQ(j["limiting_wheels"].size(), 4U);
}

TEST(MecanumKinRegion, PrintsACounterClockwisePolygonOnEveryPreset) {
  for (const std::string& path : AllPresetPaths()) {
    SCOPED_TRACE(path);
    const json j = RunJson({"--config", path, "region", "--wz", "0.5"});
    ASSERT_EQ(j["empty"], false);
    const json& v = j["vertices"];
    ASSERT_GE(v.size(), 3U);
    double twice_area = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const json& a = v[i];
      const json& b = v[(i + 1) % v.size()];
      twice_area += a["vx_m_s"].get<double>() * b["vy_m_s"].get<double>() - b["vx_m_s"].get<double>() * a["vy_m_s"].get<double>();
      EXPECT_GE(a["limiting_wheels"].size(), 2U);
    }
    EXPECT_GT(twice_area, 0.0);
    EXPECT_THAT(RunKin({"--config", path, "region", "--wz", "0.5"}).out, HasSubstr("counter-clockwise"));
  }
}

TEST(MecanumKinRegion, EmptyWhenTheYawRateAloneExceedsTheLimits) {
  const json j = RunJson({"region", "--wz", "4"});  // paper: |wz| <= L r / (l + w) = 3.33 rad/s
  EXPECT_EQ(j["empty"], true);
  EXPECT_TRUE(j["vertices"].empty());
  EXPECT_EQ(j["wheels_over_limit"].size(), 4U);
  EXPECT_NEAR(j["max_abs_wz_rad_s"].get<double>(), 30.0 * 0.05 / 0.45, 1e-12);
  EXPECT_THAT(RunKin({"region", "--wz", "4"}).out, HasSubstr("empty"));
}

TEST(MecanumKinOptions, AcceptsEqualsFormPlusSignAndOptionsAfterTheCommand) {
  const json a = RunJson({"inverse", "--vx=+0.5", "--config=config/youbot.json"});
  EXPECT_EQ(a["robot"], "youbot");
  EXPECT_NEAR(a["request"]["twist_B"]["vx_m_s"].get<double>(), 0.5, 1e-15);
  const json b = RunJson({"max-twist", "--wz", "-1e-1"});  // a negative value is a value, not an option
  EXPECT_LT(b["twist_B"]["wz_rad_s"].get<double>(), 0.0);
}

TEST(MecanumKinOptions, HelpPrintsUsageAndExitsZero) {
  const RunResult r = RunKin({"--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("usage: mecanum-kin"));
  EXPECT_EQ(r.err, "");
}

TEST(MecanumKinErrors, UsageErrorsPrintOneLineAndExit2) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"inverse", "--foo", "1"}, "unknown option '--foo'"},
      {{"inverse", "-x"}, "unknown option '-x'"},
      {{"inverse", "--vx"}, "option --vx needs a value"},
      {{"inverse", "--vx", "--vy", "1"}, "option --vx needs a value"},
      {{"inverse", "--vx="}, "option --vx needs a value"},
      {{"inverse", "--vx", "abc"}, "--vx: not a number (got 'abc')"},
      {{"inverse", "--vx", "1.5x"}, "--vx: not a number (got '1.5x')"},
      {{"inverse", "--vy", "1e400"}, "--vy: number out of range for a double (got '1e400')"},
      {{"inverse", "--wz", "nan"}, "--wz: must be a finite number (got 'nan')"},
      {{"inverse", "--wz", "-inf"}, "--wz: must be a finite number (got '-inf')"},
      {{"inverse", "--vx", "1", "--vx", "2"}, "option --vx given twice"},
      {{"inverse", "--frame", "up"}, "--frame: must be body or world (got 'up')"},
      {{"inverse", "--theta", "1"}, "--theta applies only with --frame world"},
      {{"inverse", "--frame", "world"}, "--frame world needs --theta"},
      {{"info", "--vx", "1"}, "option --vx does not apply to 'info'"},
      {{"region", "--vx", "1"}, "option --vx does not apply to 'region'"},
      {{"sideways"}, "unknown command 'sideways'"},
      {{}, "missing command"},
      {{"info", "extra"}, "unexpected argument 'extra'"},
      {{"--json", "=x", "info"}, "unknown command '=x'"},
      {{"--json=1", "info"}, "option --json takes no value"},
      {{"forward"}, "forward needs --wheels"},
      {{"forward", "--wheels", "1,2,3"}, "--wheels: expected 4 values (front_left, front_right, rear_right, rear_left), got 3"},
      {{"forward", "--wheels", "1,,3,4"}, "--wheels value 2: not a number (got '')"},
      {{"forward", "--wheels", "1,2,3,nan"}, "--wheels value 4: must be a finite number"},
      {{"max-twist"}, "max-twist: the direction (--vx, --vy, --wz) must not be zero"},
      {{"max-twist", "--vx", "0", "--vy", "0"}, "must not be zero"},
  };
  for (const Case& c : cases) {
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    SCOPED_TRACE("args: " + joined);
    ExpectOneLineError(RunKin(c.args), 2, c.message);
    // --json does not change how errors are reported.
    std::vector<std::string> with_json = c.args;
    with_json.push_back("--json");
    if (c.args.empty() || c.args[0] != "--json") ExpectOneLineError(RunKin(with_json), 2, c.message);
  }
}

TEST(MecanumKinErrors, InvalidConfigPrintsFilePathAndRuleAndExits1) {
  std::ifstream in(std::filesystem::path(kSourceDir) / "config" / "paper_mecanum.json");
  json j = json::parse(in);
  j["wheels"][2]["gamma_deg"] = 91;
  const std::string path = (ScratchDir() / "gamma91.json").string();
  std::ofstream(path) << j.dump(2);
  ExpectOneLineError(RunKin({"--config", path, "info"}), 1,
                     path + ": /wheels/2/gamma_deg: must be between -89 and 89 (got 91)");
  std::filesystem::remove(path);
}

TEST(MecanumKinErrors, Rank2ConfigNamesTheRankAndExits1) {
  std::ifstream in(std::filesystem::path(kSourceDir) / "config" / "paper_mecanum.json");
  json j = json::parse(in);
  for (auto& w : j["wheels"]) w["gamma_deg"] = 0;
  const std::string path = (ScratchDir() / "rank2.json").string();
  std::ofstream(path) << j.dump(2);
  ExpectOneLineError(RunKin({"--config", path, "inverse", "--vx", "1"}), 1, "/wheels: H(0) has rank 2, needs 3");
  std::filesystem::remove(path);
}

TEST(MecanumKinErrors, UnparsableConfigIsOneLineAndExits1) {
  const std::string overflow = (ScratchDir() / "overflow.json").string();
  std::ofstream(overflow) << "{\"wheels\": [1e400]}";
  ExpectOneLineError(RunKin({"--config", overflow, "info"}), 1, overflow + ": /: invalid JSON: ");
  const std::string truncated = (ScratchDir() / "truncated.json").string();
  std::ofstream(truncated) << "{\n\"name\":\n";
  ExpectOneLineError(RunKin({"--config", truncated, "info"}), 1, truncated + ": /: invalid JSON: ");
  std::filesystem::remove(overflow);
  std::filesystem::remove(truncated);
}

TEST(MecanumKinErrors, MissingDefaultConfigExits1) {
  // The default path is relative to the working directory: not found in /.
  ExpectOneLineError(RunKin({"info"}, "/"), 1, "config/paper_mecanum.json: /: cannot open the file for reading");
  ExpectOneLineError(RunKin({"--config", "/nonexistent.json", "info"}), 1, "/nonexistent.json: /: cannot open");
}

}  // namespace
}  // namespace mecanumd
