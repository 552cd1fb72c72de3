#pragma once
// Builds the drive a config asks for. The server calls this once at start.

#include "core/config/robot_config.hpp"
#include "core/drive/can/can_socket.hpp"
#include "core/drive/drive.hpp"

#include <memory>

namespace mecanumd {

/// Creates the drive named by config.drive.kind (one of kDriveKinds). Throws
/// std::invalid_argument naming the field and the known kinds otherwise.
/// `can_socket`: an already open CAN socket for the socketcan kind (--can-fd);
/// empty = the drive opens /drive/socketcan/interface. Not RT.
[[nodiscard]] std::unique_ptr<Drive> MakeDrive(const RobotConfig& config, can::CanSocket can_socket = {});

}  // namespace mecanumd
