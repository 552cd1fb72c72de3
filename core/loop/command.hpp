#pragma once
// Commands into the control loop: one value type for every source (REST,
// WebSocket, tests). Trivially copyable-sized, fixed capacity, no allocation.

#include "core/config/robot_config.hpp"
#include "core/kinematics/types.hpp"

#include <array>
#include <cstdint>

namespace mecanumd {

namespace motion {
class Trajectory;
}

enum class CommandKind : std::uint8_t {
  kTwist,          ///< hold a chassis twist (body or world frame) until the watchdog
  kWheels,         ///< hold direct wheel speeds (uniformly scaled to the limits)
  kStop,           ///< ramp to zero at the stop deceleration
  kEStop,          ///< latch the e-stop: ramp to zero at the e-stop deceleration
  kEStopClear,     ///< clear the e-stop latch (the robot stays still until a new command)
  kFaultClear,     ///< ask the drive to clear faults; leaves fault mode if none remains
  kOdometryReset,  ///< set the pose estimate to `pose`
  kSetLimits,      ///< apply new live limits at this cycle boundary
  kCommanderLost,  ///< the commanding client disconnected: stop at once (if it still commands)
  kPlan,           ///< track `trajectory` (planned motion: goto, path) from this cycle on
};

/// What a planned motion was asked as (reported back in the state).
enum class PlanKind : std::uint8_t { kGoto, kPath };

enum class Frame : std::uint8_t { kBody, kWorld };

/// Limits that may change while the loop runs; a value, so applying it is one
/// copy at a cycle boundary and nothing has to be freed on the loop.
struct LiveLimits {
  std::uint8_t wheel_count{0};
  std::array<double, kMaxWheels> max_wheel_speed_rad_s{};
  std::array<double, kMaxWheels> max_accel_rad_s2{};
  MotionLimits motion;
};

/// Builds LiveLimits from a validated config. Not RT (reads vectors).
[[nodiscard]] LiveLimits LiveLimitsFromConfig(const RobotConfig& config);

/// Identifies who sent a command. 0 is anonymous (REST); WebSocket clients
/// use their connection id, so a disconnect can stop only its own motion.
using SourceId = std::uint64_t;

struct Command {
  CommandKind kind{CommandKind::kStop};
  Frame frame{Frame::kBody};
  /// kTwist: (wz, vx, vy); body twist for kBody, world q_dot for kWorld.
  std::array<double, 3> twist{};
  /// kWheels: signed wheel speeds (rad/s), `wheel_count` of them.
  std::uint8_t wheel_count{0};
  std::array<double, kMaxWheels> wheel_speed_rad_s{};
  Pose2d pose;        ///< kOdometryReset
  LiveLimits limits;  ///< kSetLimits
  SourceId source{0};
  /// kPlan: the finished trajectory, in storage owned by the ControlLoop's
  /// TrajectoryPool; immutable while the loop may read it (the server reuses
  /// a slot only after the telemetry shows the loop has let go of it).
  const motion::Trajectory* trajectory{nullptr};
  std::uint64_t plan_id{0};  ///< kPlan: > 0, increasing
  PlanKind plan_kind{PlanKind::kGoto};
  /// kTwist, kWheels: replace a running plan (otherwise refused while one runs).
  bool preempt{false};
  /// CLOCK_MONOTONIC (ns) when the command was submitted (ControlLoop::TrySubmit
  /// stamps it when 0): the server's receipt, so a command's watchdog time
  /// counts from there, not from when the loop got round to it (a loop stalled
  /// by SIGSTOP or starved must not obey a twist that is stale by then).
  std::int64_t submitted_ns{0};
};

}  // namespace mecanumd
