#pragma once
// Simulated nodes matching a SocketCAN config: one per wheel, with the
// configured node id, protocol, firmware, heartbeat period and device units.

#include "core/config/robot_config.hpp"
#include "core/drive/can/sim/sim_bus.hpp"

#include <memory>

namespace mecanumd::can::sim {

struct SimBusOptions {
  double encoder_period_s{0.0};    ///< ODrive cyclic encoder message; 0 = one per CAN period
  double odrive_watchdog_s{-1.0};  ///< < 0: drive_watchdog_s from the config
  double accel_turns_s2{200.0};
};

inline void AddNodesFromConfig(const RobotConfig& config, SimBus& bus, const SimBusOptions& options = {}) {
  const SocketCanSettings& sc = config.drive.socketcan;
  for (const CanWheelSettings& w : sc.wheels) {
    std::unique_ptr<SimNode> node;
    if (sc.protocol == CanProtocol::kOdrive) {
      SimOdriveSettings s;
      s.firmware = sc.odrive_firmware == OdriveFirmware::k05 ? odrive::Firmware::k05 : odrive::Firmware::k06;
      s.heartbeat_period_s = sc.heartbeat_period_s;
      s.encoder_period_s = options.encoder_period_s > 0.0 ? options.encoder_period_s : 1.0 / sc.can_rate_hz;
      if (sc.odrive_request_encoder) s.encoder_period_s = 0.0;
      s.watchdog_timeout_s = options.odrive_watchdog_s >= 0.0 ? options.odrive_watchdog_s : sc.drive_watchdog_s;
      node = std::make_unique<SimOdrive>(static_cast<std::uint8_t>(w.node_id), s);
    } else {
      SimCia402Settings s;
      s.heartbeat_period_s = sc.heartbeat_period_s;
      s.velocity_units_per_turn_s = w.velocity_units_per_turn_s;
      s.counts_per_turn = w.counts_per_turn;
      node = std::make_unique<SimCia402>(static_cast<std::uint8_t>(w.node_id), s);
    }
    node->accel_turns_s2 = options.accel_turns_s2;
    bus.Add(std::move(node));
  }
}

}  // namespace mecanumd::can::sim
