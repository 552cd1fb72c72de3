#pragma once
// The robot's configuration: geometry, limits, loop, drive and server settings.
// Plain values; parsing and validation live in config_json.{hpp,cpp}.

#include "core/drive/drive.hpp"
#include "core/kinematics/types.hpp"
#include "core/kinematics/wheel_geometry.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mecanumd {

/// Per-wheel settings beyond geometry: the acceleration limit (live-changeable).
struct WheelLimits {
  double max_accel_rad_s2{50.0};  ///< magnitude of the per-wheel acceleration limit
  bool operator==(const WheelLimits&) const = default;
};

/// Limits that may change while the loop runs (PATCH /api/v1/config).
struct MotionLimits {
  double stop_decel_rad_s2{100.0};   ///< per-wheel deceleration for stop / watchdog
  double estop_decel_rad_s2{400.0};  ///< per-wheel deceleration for e-stop and faults' ramp
  double watchdog_s{0.5};            ///< a motion command holds this long (> 0)
  bool operator==(const MotionLimits&) const = default;
};

struct RealtimeSettings {
  bool enabled{true};           ///< try SCHED_FIFO + mlockall; falls back with a warning
  int priority{80};             ///< SCHED_FIFO priority, 1..99
  std::optional<int> cpu;       ///< pin the loop thread to this CPU
  bool operator==(const RealtimeSettings&) const = default;
};

struct LoopSettings {
  double rate_hz{1000.0};  ///< 50..5000
  RealtimeSettings realtime;
  bool operator==(const LoopSettings&) const = default;
};

/// One scripted fault of the simulated drive (/drive/sim/faults): injected
/// into `wheel` when the loop time reaches `at_s`, as SimDrive::InjectFault does.
/// Feedback the simulated drive can be made to report wrongly (tests of the
/// loop's feedback checks): the drive itself does not call it a fault.
enum class SimFeedbackCorruption : std::uint8_t {
  kNone,
  kNanSpeed,         ///< the measured speed is NaN
  kImpossibleSpeed,  ///< the measured speed is 1e6 rad/s
  kNanPosition,      ///< the measured position is NaN
};

struct SimScriptedFault {
  WheelIndex wheel{};                         ///< resolved from the wheel's name by the loader
  DriveFault fault{DriveFault::kDriveError};  ///< kStalled, kEncoderFrozen or kDriveError; kNone with a corruption
  double at_s{0.0};                           ///< loop time (s since start), >= 0
  bool persistent{false};                     ///< true: ClearFaults() cannot clear it
  SimFeedbackCorruption corruption{SimFeedbackCorruption::kNone};  ///< wrong feedback instead of a fault
  bool operator==(const SimScriptedFault&) const = default;
};

struct SimDriveSettings {
  double time_constant_s{0.02};          ///< first-order velocity response
  double max_accel_rad_s2{400.0};        ///< motor's own acceleration ceiling
  int encoder_counts_per_rev{0};         ///< 0: no quantization
  double noise_rad_s{0.0};               ///< std-dev of speed noise
  std::uint64_t seed{1};
  std::vector<SimScriptedFault> faults;  ///< scripted fault injection (rehearsals, tests)
  /// Wheels whose simulated motor turns the wrong way (a swapped motor lead):
  /// the wheel moves at minus its command. Rehearses the dashboard's wheel check.
  std::vector<WheelIndex> inverted_wheels;
  /// The simulated enable takes this long (a real drive's calibration or
  /// brake release): the drive is "activating" meanwhile.
  double enable_delay_s{0.0};
  /// Activation fails (naming the wheels, "enable_timeout") beyond this.
  double activate_timeout_s{5.0};
  bool operator==(const SimDriveSettings&) const = default;
};

enum class CanProtocol : std::uint8_t { kOdrive, kCia402 };
enum class OdriveFirmware : std::uint8_t { k05, k06 };

/// One wheel's drive on the CAN bus (/drive/socketcan/wheels/i, in /wheels order).
struct CanWheelSettings {
  int node_id{1};                          ///< ODrive 0..63, CiA 402 1..127
  double gear_ratio{1.0};                  ///< motor turns per wheel turn, > 0
  int direction{1};                        ///< +1, or -1 for a motor mounted mirrored
  double velocity_units_per_turn_s{1.0};   ///< CiA 402: device velocity units per motor turn/s
  double counts_per_turn{1.0};             ///< CiA 402: position units per motor turn
  bool operator==(const CanWheelSettings&) const = default;
};

/// The SocketCAN backend (/drive/socketcan). See docs/socketcan.md.
struct SocketCanSettings {
  std::string interface{"can0"};
  int bitrate{1000000};                    ///< bit/s, for the bus-load check
  double can_rate_hz{100.0};               ///< CAN I/O rate; loop.rate_hz / can_rate_hz must be a whole number
  CanProtocol protocol{CanProtocol::kOdrive};
  OdriveFirmware odrive_firmware{OdriveFirmware::k06};
  bool odrive_vel_ramp{false};             ///< input mode VEL_RAMP instead of PASSTHROUGH
  bool odrive_request_encoder{false};      ///< RTR Get_Encoder_Estimates each CAN cycle (else the ODrive's cyclic message)
  double heartbeat_period_s{0.1};          ///< the drives' heartbeat period
  int heartbeat_lost_periods{3};           ///< heartbeat lost after this many periods
  int stale_feedback_cycles{3};            ///< feedback stale after this many CAN cycles
  double drive_watchdog_s{0.3};            ///< drive-side stop after controller silence (CiA 402 consumer; ODrive watchdog_timeout to set)
  int controller_node_id{127};             ///< CiA 402: the controller's heartbeat node id
  double controller_heartbeat_s{0.05};     ///< CiA 402: the controller's heartbeat period
  double startup_timeout_s{5.0};           ///< configure + enable, all drives
  double reset_timeout_s{5.0};             ///< a fault reset
  int max_tx_failure_cycles{10};           ///< consecutive CAN cycles with a frame not queued -> fault
  double standstill_rad_s{0.05};           ///< shutdown waits for |wheel speed| below this
  std::vector<CanWheelSettings> wheels;    ///< one per /wheels entry
  bool operator==(const SocketCanSettings&) const = default;
};

struct DriveSettings {
  std::string kind{"sim"};  ///< one of kDriveKinds (core/drive/drive_kinds.hpp)
  SimDriveSettings sim;
  SocketCanSettings socketcan;
  bool operator==(const DriveSettings&) const = default;
};

struct ServerSettings {
  std::string bind{"127.0.0.1"};
  int port{8080};
  int ws_port{8081};
  std::optional<std::string> token;        ///< API token; MECANUMD_TOKEN overrides
  bool allow_remote_without_token{false};  ///< permits a non-loopback bind without a token
  bool protect_reads{false};               ///< token also needed for GET
  std::string web_root{"web"};
  std::string log_level{"info"};
  /// Extra names the server answers to besides IP literals, localhost and the
  /// machine's host names (the Host check against DNS rebinding).
  std::vector<std::string> allowed_hosts;
  /// Extra web origins ("https://ops.example:443") whose pages may send
  /// commands and open the WebSocket, besides the server's own dashboard.
  std::vector<std::string> allowed_origins;
  bool operator==(const ServerSettings&) const = default;
};

struct WebSocketSettings {
  int max_clients{32};
  int max_message_bytes{65536};
  double idle_timeout_s{30.0};
  double backlog_close_s{5.0};  ///< a client backed up this long is closed
  /// Per-client command budget: a token bucket refilled at this rate with
  /// room for a burst of max_command_burst; excess messages get "rate_limited".
  double max_commands_per_s{100.0};
  int max_command_burst{20};
  bool operator==(const WebSocketSettings&) const = default;
};

/// VDA 5050 over MQTT (docs/fleet.md). Off by default.
struct FleetSettings {
  bool enabled{false};
  std::string broker{"mqtt://127.0.0.1:1883"};  ///< mqtt://HOST[:PORT] or mqtts://HOST[:PORT]
  std::string client_id;                        ///< empty: "{manufacturer}-{serial_number}"
  std::optional<std::string> username;
  /// The password comes from MECANUMD_MQTT_PASSWORD or this file, never from the config itself.
  std::optional<std::string> password_file;
  std::string ca_file;    ///< mqtts: CA certificate(s) to verify the broker (empty: the system's)
  std::string cert_file;  ///< mqtts: client certificate (optional)
  std::string key_file;   ///< mqtts: client key (optional)
  std::string interface_name{"uagv"};
  std::string manufacturer{"mecanumd"};
  std::string serial_number{"mecanumd-1"};
  std::string map_id{"map"};
  double state_interval_s{30.0};    ///< a state at least this often (besides every change)
  double visualization_hz{1.0};     ///< 0: no visualization messages
  int keepalive_s{10};
  int reconnect_min_s{1};           ///< backoff from this...
  int reconnect_max_s{30};          ///< ...doubling up to this
  double local_hold_s{5.0};         ///< operatingMode stays MANUAL this long after a local operator's last motion command
  double deviation_xy_m{0.05};      ///< the vehicle's normal tolerance for a node (allowedDeviationXY 0 or absent)
  double deviation_theta_rad{0.10}; ///< same for allowedDeviationTheta
  double height_m{0.0};             ///< factsheet heightMax (not known from the wheels: set it)
  double wheel_width_m{0.04};       ///< factsheet wheel width
  bool operator==(const FleetSettings&) const = default;
};

struct RobotConfig {
  std::string name;
  std::string description;
  std::vector<WheelSpec> wheels;
  std::vector<WheelLimits> wheel_limits;  ///< same order and size as wheels
  MotionLimits limits;
  LoopSettings loop;
  DriveSettings drive;
  ServerSettings server;
  WebSocketSettings websocket;
  FleetSettings fleet;
  bool operator==(const RobotConfig&) const = default;
};

}  // namespace mecanumd
