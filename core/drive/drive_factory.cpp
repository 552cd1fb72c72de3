#include "core/drive/drive_factory.hpp"

#include "core/drive/sim_drive.hpp"

#include <stdexcept>

namespace mecanumd {

std::unique_ptr<Drive> MakeDrive(const RobotConfig& config) {
  if (config.drive.kind == "sim") return std::make_unique<SimDrive>(config.drive.sim, config.wheels.size());
  throw std::invalid_argument("/drive/kind: unknown drive kind (known: \"sim\") (got \"" + config.drive.kind + "\")");
}

}  // namespace mecanumd
