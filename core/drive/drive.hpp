#pragma once
// The drive seam: one small interface between the control loop and the motors.
// The simulated drive and the SocketCAN drives implement it; the loop owns it
// and drives its lifecycle (ControlLoop::Start / Shutdown, faults/clear):
//
//   unconfigured --Configure()--> inactive --Activate() / BeginActivate()--> activating --> active
//   active --a fault--> error --ClearFaults()--> resetting --> active (or error again)
//   activating --timeout--> error;  any --Deactivate()--> inactive
//
// Configure() sets parameters without motion; Activate() enables and waits
// (off the loop, before it runs); BeginActivate() only starts the enable
// sequence and every Read() polls it (never waits), so a slow drive can come
// up while the loop already runs. Write() on a drive that is not active
// returns DriveStatus::kInactive and moves nothing.

#include "core/kinematics/types.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <string_view>

namespace mecanumd {

/// Per-wheel fault a drive can report. kNone means healthy.
enum class DriveFault : std::uint8_t {
  kNone,
  kStalled,         ///< commanded to move, does not
  kEncoderFrozen,   ///< position feedback stopped changing while moving
  kDriveError,      ///< the drive reported an error (over-current, over-temperature, ...)
  kCommTimeout,     ///< no feedback from the drive in time
  kInvalidFeedback, ///< the drive reported a non-finite or physically impossible speed or position (found by the loop)
  kInvalidValue,    ///< a non-finite value reached the loop's limiters (found by the loop; never passed on)
};

/// Where a drive is in its lifecycle (see the diagram above).
enum class DriveLifecycle : std::uint8_t { kUnconfigured, kInactive, kActivating, kActive, kError, kResetting };

/// "unconfigured", "inactive", "activating", "active", "error", "resetting".
[[nodiscard]] constexpr const char* DriveLifecycleName(DriveLifecycle s) {
  switch (s) {
    case DriveLifecycle::kUnconfigured: return "unconfigured";
    case DriveLifecycle::kInactive: return "inactive";
    case DriveLifecycle::kActivating: return "activating";
    case DriveLifecycle::kActive: return "active";
    case DriveLifecycle::kError: return "error";
    case DriveLifecycle::kResetting: return "resetting";
  }
  return "";
}

/// Counters of a bus backend (SocketCAN), copied into each telemetry
/// snapshot: fixed size, trivially copyable. present = false for drives
/// without a bus (the simulator).
struct DriveBusCounters {
  bool present{false};
  std::uint64_t tx_frames{0};
  std::uint64_t rx_frames{0};
  std::uint64_t tx_queue_full{0};  ///< ENOBUFS / EAGAIN: dropped, not retried
  std::uint64_t tx_errors{0};
  std::uint64_t rx_errors{0};
  std::uint64_t error_frames{0};
  std::uint64_t bus_off{0};
  std::uint64_t bus_cycles{0};     ///< CAN cycles run (loop cycles / divider)
  std::array<std::uint64_t, kMaxWheels> heartbeat_timeouts{};  ///< per wheel (node)
};

/// Small status returned by the real-time methods (no exceptions on the loop).
enum class DriveStatus : std::uint8_t { kOk, kFault, kInactive };

/// Feedback of one cycle; fixed capacity, trivially copyable.
struct DriveFeedback {
  std::uint8_t wheel_count{0};
  std::array<double, kMaxWheels> speed_rad_s{};     ///< measured, signed
  std::array<double, kMaxWheels> position_rad{};    ///< accumulated encoder angle
  std::array<DriveFault, kMaxWheels> fault{};
  /// Optional finer reason per wheel (a static string such as "heartbeat_lost"), or nullptr.
  std::array<const char*, kMaxWheels> fault_detail{};
};

class Drive {
 public:
  virtual ~Drive() = default;

  /// "sim", "socketcan", ... (a static string).
  [[nodiscard]] virtual std::string_view kind() const = 0;

  /// Off the loop: opens the drive and sets its parameters; no motion.
  /// unconfigured -> inactive. Throws std::runtime_error with a clear message
  /// (naming the wheel) if it cannot.
  virtual void Configure() = 0;

  /// Off the loop, before the loop runs: enables every wheel and waits for it,
  /// at most the drive's activation timeout. inactive -> active. Throws
  /// std::runtime_error naming the wheel that did not come up and its state,
  /// leaving the drive inactive.
  virtual void Activate() = 0;

  /// Off the loop or on it (RT-safe, non-blocking): starts the enable sequence
  /// and returns at once (inactive -> activating). Each Read() then polls it:
  /// active when every wheel is enabled, error (wheels reported with
  /// detail "enable_timeout") when the activation timeout passes first.
  virtual void BeginActivate() = 0;

  /// Any thread (lock-free): the lifecycle state.
  [[nodiscard]] virtual DriveLifecycle lifecycle() const = 0;

  /// Configure() then Activate().
  void Start() {
    Configure();
    Activate();
  }

  /// On the loop (RT-safe, non-blocking): sends this cycle's wheel speed
  /// commands (rad/s, signed). `time_s` is the loop time, `period_s` the
  /// measured period of this cycle.
  virtual DriveStatus Write(const WheelVector& command_rad_s, double time_s, double period_s) = 0;

  /// On the loop (RT-safe, non-blocking): the newest feedback.
  virtual DriveStatus Read(DriveFeedback& feedback, double time_s, double period_s) = 0;

  /// On the loop (RT-safe): tries to clear latched drive faults. Returns true
  /// if no fault remains. A drive whose reset takes time (real drives confirm
  /// by their next heartbeat) starts it, returns false and reports
  /// fault_reset_pending() until it has completed or failed.
  virtual bool ClearFaults() = 0;

  /// On the loop (RT-safe): a reset started by ClearFaults() is still running.
  [[nodiscard]] virtual bool fault_reset_pending() const { return false; }

  /// The feedback's position_rad comes from encoders (odometry may integrate
  /// position deltas); false: positions are integrated speeds.
  [[nodiscard]] virtual bool reports_positions() const { return false; }

  /// On the loop (RT-safe): the bus counters, if the drive has a bus.
  virtual void ReadBusCounters(DriveBusCounters& out) const { out = DriveBusCounters{}; }

  /// Off the loop (after the loop stopped): commands zero, disables, and waits
  /// at most `timeout` for the drive to confirm (-> inactive). Returns true if
  /// it confirmed.
  virtual bool Deactivate(std::chrono::milliseconds timeout) = 0;
  bool Stop(std::chrono::milliseconds timeout) { return Deactivate(timeout); }
};

}  // namespace mecanumd
