#pragma once
// A SocketCanDrive on one end of a socketpair and the simulated nodes on the
// other, stepped in lockstep on one simulated clock: off the loop (start-up,
// shutdown) through the drive's hooks, on the loop through Step().

#include "core/config/config_json.hpp"
#include "core/drive/can/sim/sim_from_config.hpp"
#include "core/drive/socketcan_drive.hpp"
#include "core/loop/control_loop.hpp"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace mecanumd::testing {

inline RobotConfig CanConfig(CanProtocol protocol, double loop_rate_hz = 100.0, double can_rate_hz = 100.0) {
  RobotConfig c = LoadConfigFile(std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json");
  c.loop.rate_hz = loop_rate_hz;
  c.loop.realtime.enabled = false;
  c.drive.kind = "socketcan";
  SocketCanSettings& s = c.drive.socketcan;
  s.interface = "test";
  s.protocol = protocol;
  s.can_rate_hz = can_rate_hz;
  s.heartbeat_period_s = 0.1;
  s.drive_watchdog_s = 0.3;
  s.controller_heartbeat_s = 0.05;
  s.startup_timeout_s = 3.0;
  s.reset_timeout_s = 2.0;
  // Different gear ratios and mirrored motors, so that a mix-up shows.
  const double gears[] = {1.0, 2.0, 5.0, 10.0};
  const int directions[] = {1, -1, 1, -1};
  s.wheels.clear();
  for (std::size_t i = 0; i < c.wheels.size(); ++i) {
    CanWheelSettings w;
    w.node_id = static_cast<int>(i) + 1;
    w.gear_ratio = gears[i % 4];
    w.direction = directions[i % 4];
    if (protocol == CanProtocol::kCia402) {
      w.velocity_units_per_turn_s = 1000.0;  // milli-turns per second
      w.counts_per_turn = 4096.0;
    }
    s.wheels.push_back(w);
  }
  return c;
}

/// The commanded velocity in a host frame (ODrive Set_Input_Vel or CiA 402
/// RPDO1, in the drive's units), or NaN for any other frame.
inline double CommandIn(const can::Frame& f, CanProtocol p) {
  const std::uint32_t id = can::StandardId(f);
  if (p == CanProtocol::kOdrive) return can::odrive::CmdOf(id) == can::odrive::kSetInputVel ? can::GetF32(f, 0) : NAN;
  return (id & 0x780) == can::cia402::kRpdo1Base ? can::GetI32(f, 2) : NAN;
}

/// The drive, the simulated bus and the shared simulated clock.
struct CanRig {
  explicit CanRig(const RobotConfig& c, can::sim::SimBusOptions options = {}) : config(c) {
    auto [host, bus_end] = can::CanSocket::Pair();
    bus = std::make_unique<can::sim::SimBus>(std::move(bus_end));
    can::sim::AddNodesFromConfig(config, *bus, options);
    can_period_s = 1.0 / config.drive.socketcan.can_rate_hz;
    SocketCanDrive::OffLoopHooks hooks;
    hooks.now_s = [this] { return clock_s; };
    hooks.wait = [this](double) {
      clock_s += can_period_s;
      bus->Process(clock_s);
    };
    auto d = std::make_unique<SocketCanDrive>(config, std::move(host), hooks);
    drive = d.get();
    owned_drive = std::move(d);
  }

  /// Moves the drive into a ControlLoop (stepping mode); Start() as the loop does.
  ControlLoop& MakeLoop(ControlLoop::Activation activation = ControlLoop::Activation::kBeforeLoop) {
    loop = std::make_unique<ControlLoop>(config, std::move(owned_drive));
    loop->Start(activation);
    return *loop;
  }

  /// One loop cycle, then the nodes answer at the same (node) time.
  void Step() {
    const double dt = 1.0 / config.loop.rate_hz;
    loop->Step(dt);
    loop_time_s += dt;
    clock_s = drive->NodeTime(loop_time_s);
    bus->Process(clock_s);
  }
  void StepFor(double seconds) {
    const int n = static_cast<int>(seconds * config.loop.rate_hz + 0.5);
    for (int i = 0; i < n; ++i) Step();
  }

  /// Frames the nodes received from the host since `from_s` (node time).
  std::vector<can::sim::LoggedFrame> Received(double from_s = -1.0) {
    std::vector<can::sim::LoggedFrame> out;
    for (const auto& f : bus->received()) {
      if (f.time_s >= from_s) out.push_back(f);
    }
    return out;
  }

  RobotConfig config;
  std::unique_ptr<can::sim::SimBus> bus;
  SocketCanDrive* drive{nullptr};
  std::unique_ptr<SocketCanDrive> owned_drive;
  std::unique_ptr<ControlLoop> loop;
  double clock_s{0.0};
  double loop_time_s{0.0};
  double can_period_s{0.01};
};

}  // namespace mecanumd::testing
