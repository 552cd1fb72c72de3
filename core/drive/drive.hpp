#pragma once
// The drive seam: one small interface between the control loop and the motors.
// The simulated drive and the SocketCAN drives implement it; the loop owns it.
//
// Lifecycle (enforced by implementations): constructed -> Start() -> active
// (Write/Read each cycle) -> Stop() -> stopped. Write() on a drive that is not
// active returns DriveStatus::kInactive and moves nothing.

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

  /// Off the loop: opens and enables the drive. Throws std::runtime_error with
  /// a clear message if it cannot.
  virtual void Start() = 0;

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

  /// Off the loop: commands zero, disables, and waits at most `timeout` for
  /// the drive to confirm. Returns true if it confirmed.
  virtual bool Stop(std::chrono::milliseconds timeout) = 0;
};

}  // namespace mecanumd
