#include "core/loop/plan_tracker.hpp"

#include "core/kinematics/odometry.hpp"
#include "core/motion/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace mecanumd {

void PlanTracker::Start(const Command& command, double time_s) {
  trajectory_ = command.trajectory;
  state_ = PlanState::kRunning;
  start_s_ = time_s;
  telemetry_ = PlanTelemetry{};
  telemetry_.id = command.plan_id;
  telemetry_.kind = command.plan_kind;
  telemetry_.state = state_;
  telemetry_.duration_s = trajectory_->duration_s();
  telemetry_.remaining_s = telemetry_.duration_s;
  telemetry_.reference = trajectory_->at(0).pose_W;
}

void PlanTracker::End(PlanState state, Reason reason) {
  if (!active()) return;
  state_ = state;
  telemetry_.state = state;
  telemetry_.end_reason = reason;
  trajectory_ = nullptr;  // from here on the slot is the server's again
}

PlanTracker::Output PlanTracker::Update(double time_s, const Pose2d& pose_W) {
  Output out;
  if (!active()) return out;
  const double t = time_s - start_s_;
  const motion::TrajectorySample ref = trajectory_->Sample(t);
  const double ex = ref.pose_W.x_m - pose_W.x_m;
  const double ey = ref.pose_W.y_m - pose_W.y_m;
  const double etheta = WrapAngle(ref.pose_W.theta_rad - pose_W.theta_rad);
  const double exy = std::hypot(ex, ey);

  telemetry_.elapsed_s = t;
  telemetry_.remaining_s = std::max(0.0, telemetry_.duration_s - t);
  telemetry_.progress = ref.progress;
  telemetry_.reference = ref.pose_W;
  telemetry_.error_xy_m = exy;
  telemetry_.error_theta_rad = etheta;
  telemetry_.max_error_xy_m = std::max(telemetry_.max_error_xy_m, exy);
  telemetry_.max_error_theta_rad = std::max(telemetry_.max_error_theta_rad, std::abs(etheta));

  if (exy > settings_.max_error_m || std::abs(etheta) > settings_.max_error_rad) {
    End(PlanState::kAborted, Reason::kPlanTrackingError);
    out.ended = true;
    out.reason = Reason::kPlanTrackingError;
    return out;
  }
  if (state_ == PlanState::kRunning && t >= telemetry_.duration_s) {
    state_ = PlanState::kSettling;
    telemetry_.state = state_;
    settle_start_s_ = time_s;
  }
  if (state_ == PlanState::kSettling) {
    if (exy <= settings_.settle_xy_m && std::abs(etheta) <= settings_.settle_theta_rad) {
      End(PlanState::kCompleted, Reason::kPlanCompleted);
      out.ended = true;
      out.reason = Reason::kPlanCompleted;
      return out;
    }
    if (time_s - settle_start_s_ >= settings_.settle_timeout_s) {
      End(PlanState::kAborted, Reason::kPlanNoProgress);
      out.ended = true;
      out.reason = Reason::kPlanNoProgress;
      return out;
    }
  }
  const WorldTwist ff = settings_.feedforward_lead_s > 0.0 ? trajectory_->Sample(t + settings_.feedforward_lead_s).twist_W : ref.twist_W;
  out.twist_W = WorldTwist{ff.wz_rad_s + settings_.kp_theta_per_s * etheta, ff.vx_m_s + settings_.kp_xy_per_s * ex,
                           ff.vy_m_s + settings_.kp_xy_per_s * ey};
  return out;
}

void PlanTracker::RecordWheels(const WheelVector& command_rad_s, const WheelVector& previous_rad_s,
                               const WheelVector& measured_rad_s, const LiveLimits& limits, double dt_s) {
  if (!active()) return;  // the stop ramp after a plan is not the plan's (stop_decel may exceed the accel limit)
  for (Eigen::Index i = 0; i < command_rad_s.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    telemetry_.peak_command_speed_ratio =
        std::max(telemetry_.peak_command_speed_ratio, std::abs(command_rad_s[i]) / limits.max_wheel_speed_rad_s[k]);
    telemetry_.peak_command_accel_ratio = std::max(
        telemetry_.peak_command_accel_ratio, std::abs(command_rad_s[i] - previous_rad_s[i]) / (limits.max_accel_rad_s2[k] * dt_s));
    telemetry_.peak_measured_speed_ratio =
        std::max(telemetry_.peak_measured_speed_ratio, std::abs(measured_rad_s[i]) / limits.max_wheel_speed_rad_s[k]);
  }
}

}  // namespace mecanumd
