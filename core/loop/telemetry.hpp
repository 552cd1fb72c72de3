#pragma once
// One telemetry snapshot per cycle: what the loop did and measured. Trivially
// copyable, fixed size, so it crosses threads through a seqlock without
// allocation. Serialised to JSON only in server/ (telemetry_json), one schema
// for GET /api/v1/state and the WebSocket.

#include "core/drive/drive.hpp"
#include "core/kinematics/types.hpp"
#include "core/loop/command.hpp"

#include <array>
#include <cstdint>

namespace mecanumd {

enum class Mode : std::uint8_t { kIdle, kMoving, kStopping, kEStop, kFault };

/// Why the loop is in its mode (null in JSON for kNone).
enum class Reason : std::uint8_t {
  kNone,
  kStopRequested,         ///< a stop command
  kWatchdogExpired,       ///< no command within watchdog_s
  kEStopLatched,          ///< e-stop requested, not cleared
  kEStopCleared,          ///< e-stop cleared; waiting for a new command
  kDriveFault,            ///< a drive fault (see the wheel's fault)
  kCommanderDisconnected, ///< the commanding WebSocket client went away
  kShutdown,              ///< the process is stopping
  kPlanCompleted,         ///< a planned motion reached its goal
  kPlanTrackingError,     ///< a planned motion left its tracking-error bound
  kPlanNoProgress,        ///< a planned motion did not settle on its goal in time
  kPlanPreempted,         ///< a planned motion was replaced by a twist/wheels command with preempt
};

/// What the active command is, as the state reports it.
enum class ActiveCommand : std::uint8_t { kNone, kTwist, kWheels, kPlan };

/// Where a planned motion is: running (following the reference), settling
/// (reference at its end, waiting for the pose to arrive), or how it ended.
enum class PlanState : std::uint8_t { kNone, kRunning, kSettling, kCompleted, kCancelled, kAborted };

/// The running plan, or the last one and how it ended.
struct PlanTelemetry {
  std::uint64_t id{0};        ///< 0: no plan since start
  PlanKind kind{PlanKind::kGoto};
  PlanState state{PlanState::kNone};
  Reason end_reason{Reason::kNone};  ///< why it ended (kCompleted: kPlanCompleted)
  double elapsed_s{0.0};
  double duration_s{0.0};    ///< planned
  double remaining_s{0.0};   ///< planned time left (0 while settling)
  double progress{0.0};      ///< of the reference along the path, 0..1
  Pose2d reference;          ///< reference pose this cycle
  double error_xy_m{0.0};    ///< |reference - odometry| in x-y
  double error_theta_rad{0.0};
  double max_error_xy_m{0.0};      ///< since the plan started
  double max_error_theta_rad{0.0};
  /// Largest |u_i| / limit_i and |du_i/dt| / accel_limit_i of the commands
  /// sent to the drive, and of |measured u_i| / limit_i, over every cycle of
  /// the plan (so a client can check the limits without seeing every cycle).
  double peak_command_speed_ratio{0.0};
  double peak_command_accel_ratio{0.0};
  double peak_measured_speed_ratio{0.0};
};

/// Number of buckets of the wake-up latency histogram; bucket b counts
/// latencies in [kLatencyBucketUpperUs[b-1], kLatencyBucketUpperUs[b]).
inline constexpr std::size_t kLatencyBuckets = 16;
inline constexpr std::array<double, kLatencyBuckets> kLatencyBucketUpperUs{
    5, 10, 20, 30, 50, 75, 100, 150, 200, 300, 500, 1000, 2000, 5000, 10000, 1e300};

struct LatencySummary {
  double p50_us{0.0};
  double p99_us{0.0};
  double max_us{0.0};
};

struct LoopStats {
  double rate_hz{0.0};
  std::uint64_t cycles{0};
  std::uint64_t overruns{0};       ///< deadlines missed (skipped ahead)
  bool realtime{false};            ///< SCHED_FIFO obtained
  LatencySummary latency_window;   ///< wake-up latency over the last second
  LatencySummary latency_total;    ///< since start
  std::array<std::uint64_t, kLatencyBuckets> latency_histogram{};  ///< since start
  double latency_sum_us{0.0};      ///< sum of every wake-up latency since start
  double compute_us_last{0.0};     ///< compute time of the last cycle
  double compute_us_max{0.0};      ///< since start
  std::uint64_t events_dropped{0}; ///< loop events lost because the event ring was full
};

struct WheelTelemetry {
  double command_rad_s{0.0};   ///< sent to the drive this cycle
  double measured_rad_s{0.0};
  double position_rad{0.0};
  double limit_rad_s{0.0};
  DriveFault fault{DriveFault::kNone};
  const char* fault_detail{nullptr};  ///< the drive's finer reason (static string), or nullptr
};

/// Where the odometry's wheel motion comes from.
enum class OdometrySource : std::uint8_t { kWheelSpeeds, kWheelPositions };

struct Telemetry {
  std::uint64_t seq{0};        ///< increases by one per cycle
  double time_s{0.0};          ///< loop time since start
  Mode mode{Mode::kIdle};
  Reason reason{Reason::kNone};
  bool estop{false};

  ActiveCommand command_kind{ActiveCommand::kNone};
  Frame command_frame{Frame::kBody};
  std::array<double, 3> command_twist{};  ///< (wz, vx, vy) as requested (FK of wheels for kWheels)
  double command_age_s{0.0};
  SourceId commander{0};

  BodyTwist twist;             ///< body twist applied this cycle, after every limit
  double saturation_scale{1.0};
  std::int8_t limiting_wheel{-1};  ///< -1: none

  std::uint8_t wheel_count{0};
  std::array<WheelTelemetry, kMaxWheels> wheels{};

  BodyTwist measured_twist;    ///< FK of the measured wheel speeds
  Pose2d pose;                 ///< odometry (X_WB)

  LoopStats loop;
  bool backend_ok{true};
  std::uint64_t rejected_commands{0};  ///< motion commands refused (e-stop / fault)
  /// The latched drive fault (mode kFault): the first faulty wheel (-1 when
  /// the drive reported a fault status without naming a wheel) and its fault.
  std::int8_t fault_wheel{-1};
  DriveFault fault{DriveFault::kNone};
  /// A fault reset was asked for and the drive is still carrying it out.
  bool fault_reset_pending{false};
  OdometrySource odometry_source{OdometrySource::kWheelSpeeds};

  /// plan_id of the last kPlan command the loop handled (taken or refused):
  /// with `plan`, tells the server when a trajectory slot is free again.
  std::uint64_t plan_received_id{0};
  PlanTelemetry plan;
};

/// Events the loop reports; logged by a non-real-time thread.
enum class LoopEventKind : std::uint8_t {
  kOverrun,
  kWatchdogFired,
  kDriveFault,
  kEStopLatched,
  kEStopCleared,
  kFaultCleared,
  kCommandRejected,
  kCommanderLost,
  kPlanStarted,    ///< value: plan id
  kPlanEnded,      ///< value: plan id; wheel: the Reason (as a number)
};

struct LoopEvent {
  LoopEventKind kind{LoopEventKind::kOverrun};
  double time_s{0.0};
  std::int8_t wheel{-1};
  DriveFault fault{DriveFault::kNone};
  double value{0.0};  ///< e.g. the overrun's lateness in microseconds
};

}  // namespace mecanumd
