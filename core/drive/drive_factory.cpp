#include "core/drive/drive_factory.hpp"

#include "core/drive/drive_kinds.hpp"
#include "core/drive/sim_drive.hpp"
#include "core/drive/socketcan_drive.hpp"

#include <stdexcept>

namespace mecanumd {

std::unique_ptr<Drive> MakeDrive(const RobotConfig& config, can::CanSocket can_socket) {
  const auto kind = FindDriveKind(config.drive.kind);
  if (!kind) {
    throw std::invalid_argument("/drive/kind: unknown drive kind (known: " + DriveKindList() + ") (got \"" +
                                config.drive.kind + "\")");
  }
  switch (*kind) {
    case DriveKind::kSim:
      if (can_socket.is_open()) throw std::invalid_argument("/drive/kind: a CAN socket was given (--can-fd) but the drive kind is \"sim\"");
      return std::make_unique<SimDrive>(config.drive.sim, config.wheels.size());
    case DriveKind::kSocketCan: return std::make_unique<SocketCanDrive>(config, std::move(can_socket));
  }
  throw std::invalid_argument("/drive/kind: no factory for \"" + config.drive.kind + "\"");
}

}  // namespace mecanumd
