#pragma once
// Builds the drive a config asks for. The server calls this once at start.

#include "core/config/robot_config.hpp"
#include "core/drive/drive.hpp"

#include <memory>

namespace mecanumd {

/// Creates the drive named by config.drive.kind (one of kDriveKinds). Throws
/// std::invalid_argument naming the field and the known kinds otherwise. Not RT.
[[nodiscard]] std::unique_ptr<Drive> MakeDrive(const RobotConfig& config);

}  // namespace mecanumd
