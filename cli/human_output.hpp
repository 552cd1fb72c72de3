#pragma once
// Renders a command's JSON report (commands.hpp) as aligned tables with wheel
// names and units, for people.

#include <nlohmann/json.hpp>

#include <string>

namespace mecanumd::cli {

/// Text for the report of report["command"]; ends with a newline.
[[nodiscard]] std::string RenderHuman(const nlohmann::json& report);

}  // namespace mecanumd::cli
