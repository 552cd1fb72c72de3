#pragma once
// Closed-loop tracking of a planned trajectory, one call per cycle: the
// reference twist as feedforward plus proportional feedback on the pose error
// (reference - odometry, world frame), and the progress monitor that ends the
// plan (goal reached, tracking-error bound left, no settling). RT-safe: reads
// the immutable trajectory, allocates nothing, locks nothing.

#include "core/kinematics/types.hpp"
#include "core/loop/command.hpp"
#include "core/loop/telemetry.hpp"

#include <cstdint>

namespace mecanumd {

/// Gains and bounds of the tracking and of the progress monitor.
struct TrackingSettings {
  double kp_xy_per_s{10.0};        ///< feedback on the x-y error (m/s per m)
  double kp_theta_per_s{10.0};     ///< feedback on the heading error (rad/s per rad)
  double max_error_m{0.10};        ///< beyond this x-y error the plan is aborted
  double max_error_rad{0.30};      ///< beyond this heading error the plan is aborted
  double settle_xy_m{0.002};       ///< the goal is reached within this...
  double settle_theta_rad{0.002};  ///< ...and this
  double settle_timeout_s{2.0};    ///< after the reference ends; then "no progress"
  /// The feedforward twist is taken this far ahead of the reference pose, so
  /// that a drive whose speed follows its command with this time constant
  /// (first-order lag) is where the plan wants it (the simulator: its
  /// drive.sim.time_constant_s).
  double feedforward_lead_s{0.0};
};

class PlanTracker {
 public:
  explicit PlanTracker(TrackingSettings settings = {}) : settings_(settings) {}
  /// Off the loop, before it runs.
  void set_settings(const TrackingSettings& settings) { settings_ = settings; }

  /// Starts tracking `command.trajectory` (a kPlan command) at `time_s`.
  void Start(const Command& command, double time_s);
  [[nodiscard]] bool active() const { return state_ == PlanState::kRunning || state_ == PlanState::kSettling; }

  /// What one cycle decided.
  struct Output {
    WorldTwist twist_W;          ///< feedforward + feedback (zero when the plan ended this cycle)
    bool ended{false};           ///< the plan ended this cycle (reason below)
    Reason reason{Reason::kNone};
  };
  /// One cycle with the odometry pose. Ends the plan when it has settled on
  /// its goal, left the error bound, or not settled in time.
  [[nodiscard]] Output Update(double time_s, const Pose2d& pose_W);

  /// Accounts the wheel commands sent this cycle (and the measured speeds)
  /// towards the plan's peak ratios.
  void RecordWheels(const WheelVector& command_rad_s, const WheelVector& previous_rad_s, const WheelVector& measured_rad_s,
                    const LiveLimits& limits, double dt_s);

  /// Ends a running plan from outside (stop, e-stop, fault, replaced).
  void End(PlanState state, Reason reason);

  [[nodiscard]] const PlanTelemetry& telemetry() const { return telemetry_; }
  [[nodiscard]] std::uint64_t received_id() const { return received_id_; }
  /// Notes a kPlan command handled (taken or refused).
  void NoteReceived(std::uint64_t plan_id) { received_id_ = plan_id; }

 private:
  TrackingSettings settings_;
  const motion::Trajectory* trajectory_{nullptr};
  PlanState state_{PlanState::kNone};
  double start_s_{0.0};
  double settle_start_s_{0.0};
  std::uint64_t received_id_{0};
  PlanTelemetry telemetry_;
};

}  // namespace mecanumd
