#pragma once
// Shared helpers of the loop tests: the paper preset, a loop on a SimDrive
// (keeping a pointer to the drive for fault injection) and command builders.

#include "core/config/config_json.hpp"
#include "core/drive/sim_drive.hpp"
#include "core/loop/control_loop.hpp"

#include <memory>
#include <string>

namespace mecanumd::testing {

inline RobotConfig PaperConfig() {
  return LoadConfigFile(std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json");
}

struct LoopOnSim {
  std::unique_ptr<ControlLoop> loop;
  SimDrive* drive{nullptr};  // owned by the loop
};

inline LoopOnSim MakeLoopOnSim(const RobotConfig& config, SimFaultSettings faults = {}) {
  auto drive = std::make_unique<SimDrive>(config.drive.sim, config.wheels.size(), faults);
  LoopOnSim out;
  out.drive = drive.get();
  out.loop = std::make_unique<ControlLoop>(config, std::move(drive));
  return out;
}

inline Command TwistCommand(double vx_m_s, double vy_m_s, double wz_rad_s, Frame frame = Frame::kBody,
                            SourceId source = 0) {
  Command c;
  c.kind = CommandKind::kTwist;
  c.frame = frame;
  c.twist = {wz_rad_s, vx_m_s, vy_m_s};
  c.source = source;
  return c;
}

inline Command SimpleCommand(CommandKind kind, SourceId source = 0) {
  Command c;
  c.kind = kind;
  c.source = source;
  return c;
}

}  // namespace mecanumd::testing
