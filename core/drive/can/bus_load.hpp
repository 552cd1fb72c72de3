#pragma once
// The CAN bus load a SocketCAN configuration produces: frames per second
// times worst-case frame bits (with bit stuffing) against the bitrate. The
// config loader refuses more than kMaxBusLoad.

#include "core/config/robot_config.hpp"
#include "core/drive/can/can_frame.hpp"

#include <cstddef>

namespace mecanumd::can {

inline constexpr double kMaxBusLoad = 0.80;

struct BusLoad {
  double frames_per_s{0.0};
  double bits_per_s{0.0};
  double load{0.0};  ///< bits_per_s / bitrate
};

[[nodiscard]] inline BusLoad ComputeBusLoad(const SocketCanSettings& s, std::size_t wheel_count) {
  BusLoad b;
  auto add = [&b](double rate_hz, int data_len) {
    b.frames_per_s += rate_hz;
    b.bits_per_s += rate_hz * WorstCaseFrameBits(data_len);
  };
  const double n = static_cast<double>(wheel_count);
  const double heartbeat_hz = s.heartbeat_period_s > 0.0 ? 1.0 / s.heartbeat_period_s : 0.0;
  if (s.protocol == CanProtocol::kOdrive) {
    add(n * s.can_rate_hz, 8);                              // Set_Input_Vel
    add(n * s.can_rate_hz, 8);                              // Get_Encoder_Estimates
    if (s.odrive_request_encoder) add(n * s.can_rate_hz, 0);  // RTR requests carry no data
    add(n * heartbeat_hz, 8);                               // Heartbeat
  } else {
    add(s.can_rate_hz, 0);       // SYNC
    add(n * s.can_rate_hz, 6);   // RPDO1: controlword + target velocity
    add(n * s.can_rate_hz, 6);   // TPDO1: statusword + velocity actual
    add(n * s.can_rate_hz, 4);   // TPDO2: position actual
    add(n * heartbeat_hz, 1);    // the drives' heartbeats
    if (s.controller_heartbeat_s > 0.0) add(1.0 / s.controller_heartbeat_s, 1);
  }
  b.load = s.bitrate > 0 ? b.bits_per_s / s.bitrate : 0.0;
  return b;
}

}  // namespace mecanumd::can
