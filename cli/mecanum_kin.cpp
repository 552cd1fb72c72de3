// mecanum-kin: the paper's two questions (which wheel speeds for a chassis
// velocity; which chassis velocities the wheel limits allow) answered from a
// config file, without starting the controller. See `mecanum-kin --help`.
//
// This is an edge: every error is caught here once and printed as one line
// "mecanum-kin: ..." on stderr. Exit status 0 ok, 1 invalid config, 2 usage.

#include "cli/cli_options.hpp"
#include "cli/commands.hpp"
#include "cli/human_output.hpp"
#include "core/config/config_json.hpp"

#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitConfig = 1;
constexpr int kExitUsage = 2;

// Exactly one line, whatever the message holds.
int Fail(int status, std::string message) {
  for (char& c : message) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::cerr << "mecanum-kin: " << message << '\n';
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mecanumd;
  using namespace mecanumd::cli;

  Options options;
  try {
    options = ParseOptions(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const UsageError& e) {
    return Fail(kExitUsage, e.what());
  }
  if (options.help) {
    std::cout << UsageText();
    return kExitOk;
  }

  std::optional<Robot> robot;
  try {
    RobotConfig config = LoadConfigFile(options.config_path);
    ChassisKinematics kinematics(config.wheels);
    robot.emplace(Robot{options.config_path, std::move(config), std::move(kinematics)});
  } catch (const std::exception& e) {
    // ConfigError already reads "FILE: /json/path: rule (got X)".
    return Fail(kExitConfig, e.what());
  }

  try {
    const nlohmann::json report = RunCommand(*robot, options);
    if (options.json) {
      std::cout << report.dump(2) << '\n';
    } else {
      std::cout << RenderHuman(report);
    }
  } catch (const UsageError& e) {
    return Fail(kExitUsage, e.what());
  } catch (const std::exception& e) {
    return Fail(kExitConfig, e.what());
  }
  std::cout.flush();
  return std::cout ? kExitOk : Fail(kExitConfig, "cannot write the output");
}
