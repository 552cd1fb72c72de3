#pragma once
// The per-cycle logic of the control loop, without threads or clocks: the
// command state machine (motion, stop, e-stop, faults, watchdog), IK,
// saturation, acceleration limiting, drive I/O, FK and odometry. ControlLoop
// owns one and calls it from the loop thread (or from Step()).
//
// Everything here is RT-safe: no allocation, no lock, no syscall besides the
// drive's non-blocking Write/Read/ClearFaults, no exception.

#include "core/drive/drive.hpp"
#include "core/kinematics/kinematics.hpp"
#include "core/kinematics/odometry.hpp"
#include "core/loop/command.hpp"
#include "core/loop/plan_tracker.hpp"
#include "core/loop/spsc_ring.hpp"
#include "core/loop/telemetry.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>

namespace mecanumd {

inline constexpr std::size_t kEventRingCapacity = 256;
using EventRing = SpscRing<LoopEvent, kEventRingCapacity>;

class Controller {
 public:
  /// Not RT (called once, off the loop). `kinematics`, `drive` and `events`
  /// must outlive the controller.
  Controller(const ChassisKinematics& kinematics, Drive& drive, const LiveLimits& limits, EventRing& events);

  /// Applies one command at loop time `time_s` (commands are handled in
  /// queue order before the cycle). RT-safe.
  void Handle(const Command& command, double time_s) { Handle(command, time_s, time_s); }
  /// `received_s`: when the command reached the controller's owner, in loop
  /// time (<= time_s); a twist or wheels command already older than the
  /// watchdog is refused (counted as rejected), not obeyed.
  void Handle(const Command& command, double time_s, double received_s);

  /// One cycle at loop time `time_s` covering the period `dt_s` (> 0), in
  /// the order read -> update -> write: Read, fault check (and a pending
  /// fault reset's outcome), watchdog, target (world -> body with the
  /// odometry heading), IK, saturation, acceleration limit, Write; then FK
  /// and odometry (wheel position deltas when the drive reports positions,
  /// else speeds) and every field of `out` except seq, time_s and loop.
  /// RT-safe.
  void Cycle(double time_s, double dt_s, Telemetry& out);

  /// Latches the e-stop: cancels motion, ramps to zero at the e-stop
  /// deceleration, refuses motion until ClearEStop. Idempotent. RT-safe.
  void LatchEStop(double time_s);
  /// Clears the e-stop latch (no-op when not latched). RT-safe.
  void ClearEStop(double time_s);

  /// A measured wheel speed beyond this many times the wheel's start-up
  /// limit is physically impossible: a fault, like a non-finite value.
  static constexpr double kImpossibleSpeedFactor = 10.0;

  /// Off the loop, before it runs: gains and bounds of planned motion.
  void SetTrackingSettings(const TrackingSettings& settings) { plan_.set_settings(settings); }

  /// From now on: refuse motion and ramp to zero at the e-stop deceleration.
  void RequestShutdown(double time_s);

  /// Fills the telemetry fields the controller owns from its current state
  /// (used by Cycle and for the snapshot published before the first cycle).
  void FillTelemetry(double time_s, Telemetry& out) const;

  /// Every commanded wheel speed is exactly zero.
  [[nodiscard]] bool still() const;
  [[nodiscard]] bool shutting_down() const { return shutdown_; }
  [[nodiscard]] const Pose2d& pose() const { return odometry_.pose(); }
  [[nodiscard]] const LiveLimits& limits() const { return limits_; }
  [[nodiscard]] const WheelVector& wheel_command_rad_s() const { return command_rad_s_; }

 private:
  struct Motion {
    ActiveCommand kind{ActiveCommand::kNone};
    Frame frame{Frame::kBody};
    std::array<double, 3> twist{};  // as requested: (wz, vx, vy)
    WheelVector wheel_speed_rad_s;  // kWheels: as requested
    SourceId source{0};
    double received_s{0.0};
  };

  void AcceptMotion(const Command& command, double time_s, double received_s);
  void Reject(const Command& command, double time_s);
  [[nodiscard]] bool ValidLimits(const LiveLimits& limits) const;
  void LatchFault(const DriveFeedback& feedback, double time_s);
  /// Marks wheels whose feedback is non-finite or impossible as kInvalidFeedback
  /// and replaces their values (speed 0, last valid position) so they never
  /// reach odometry. Returns true if any wheel was invalid.
  bool CheckFeedback();
  void LatchInvalidValue(std::optional<WheelIndex> wheel, double time_s);
  void ClearFault(double time_s);
  void Emit(LoopEventKind kind, double time_s, std::int8_t wheel = -1, DriveFault fault = DriveFault::kNone,
            double value = 0.0);
  [[nodiscard]] WheelVector MotionTarget(const Motion& motion) const;
  void AcceptPlan(const Command& command, double time_s);
  /// Ends a running plan (stop, e-stop, fault, replaced, ...) and reports it.
  void EndPlan(PlanState state, Reason reason, double time_s);

  const ChassisKinematics& kinematics_;
  Drive& drive_;
  EventRing& events_;
  const Eigen::Index wheel_count_;
  LiveLimits limits_;
  Odometry odometry_;

  std::optional<Motion> motion_;
  PlanTracker plan_;
  WorldTwist plan_twist_W_;  // this cycle's tracking output (motion kind kPlan)
  Reason reason_{Reason::kNone};  // why we are idle/stopping (motion, e-stop and fault override it)
  bool estop_{false};
  bool fault_{false};
  bool shutdown_{false};
  std::int8_t fault_wheel_{-1};
  DriveFault fault_kind_{DriveFault::kNone};
  bool backend_ok_{true};
  bool reset_pending_{false};  // ClearFaults() started a reset the drive has not finished
  const bool use_positions_;   // odometry from position deltas
  bool have_positions_{false};
  std::array<double, kMaxWheels> previous_position_rad_{};
  std::uint64_t rejected_commands_{0};

  WheelVector command_rad_s_;   // sent to the drive this cycle
  double saturation_scale_{1.0};
  std::int8_t limiting_wheel_{-1};
  DriveFeedback feedback_;
  BodyTwist measured_twist_;
  std::array<double, kMaxWheels> impossible_speed_rad_s_{};  // from the start-up limits
  std::array<double, kMaxWheels> last_valid_position_rad_{};
};

}  // namespace mecanumd
