#pragma once
// The five mecanum-kin commands. Each computes its answer with the kinematics
// core and returns it as one JSON object (the --json output); the tables are
// rendered from that same object (human_output.hpp), so both always agree.

#include "cli/cli_options.hpp"
#include "core/config/robot_config.hpp"
#include "core/kinematics/kinematics.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace mecanumd::cli {

/// What every command is run against.
struct Robot {
  std::string config_path;
  RobotConfig config;
  ChassisKinematics kinematics;
};

/// Runs o.subcommand. Throws UsageError for arguments that do not fit the
/// robot (a wrong number of --wheels values, a zero max-twist direction).
[[nodiscard]] nlohmann::json RunCommand(const Robot& robot, const Options& o);

}  // namespace mecanumd::cli
