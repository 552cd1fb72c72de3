#pragma once
// Helpers shared by the kinematics tests: where the presets are, and layouts
// built in code (the paper's table 1 with symbolic l, w, r).

#include "core/config/config_json.hpp"
#include "core/kinematics/wheel_geometry.hpp"

#include <algorithm>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

namespace mecanumd::test_support {

#ifndef MECANUMD_SOURCE_DIR
#error "MECANUMD_SOURCE_DIR must name the source tree (set by tests/core/kinematics/CMakeLists.txt)"
#endif

/// The repository's config/ folder.
inline std::filesystem::path ConfigDir() { return std::filesystem::path(MECANUMD_SOURCE_DIR) / "config"; }

/// config/<file_name>.
inline std::string PresetPath(const std::string& file_name) { return (ConfigDir() / file_name).string(); }

/// Every preset config/*.json, sorted by name, so a new preset is tested without editing the tests.
inline std::vector<std::string> AllPresetPaths() {
  std::vector<std::string> paths;
  for (const auto& entry : std::filesystem::directory_iterator(ConfigDir())) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;

/// The paper's table 1: wheels 1..4 = front_left (l, w), front_right (l, -w),
/// rear_right (-l, -w), rear_left (-l, w); beta = 0; gamma = -45, +45, -45, +45 deg.
inline std::vector<WheelSpec> PaperLayout(double l_m, double w_m, double r_m, double max_wheel_speed_rad_s) {
  const double g = 45.0 * kRadPerDeg;
  return {
      {"front_left", l_m, w_m, 0.0, -g, r_m, max_wheel_speed_rad_s},
      {"front_right", l_m, -w_m, 0.0, g, r_m, max_wheel_speed_rad_s},
      {"rear_right", -l_m, -w_m, 0.0, -g, r_m, max_wheel_speed_rad_s},
      {"rear_left", -l_m, w_m, 0.0, g, r_m, max_wheel_speed_rad_s},
  };
}

}  // namespace mecanumd::test_support
