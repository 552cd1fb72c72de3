#include "core/loop/controller.hpp"

#include "core/kinematics/saturation.hpp"
#include "core/loop/accel_limit.hpp"
#include "core/motion/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace mecanumd {
namespace {

WheelVector FromArray(const std::array<double, kMaxWheels>& values, Eigen::Index n) {
  WheelVector v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = values[static_cast<std::size_t>(i)];
  return v;
}

}  // namespace

Controller::Controller(const ChassisKinematics& kinematics, Drive& drive, const LiveLimits& limits, EventRing& events)
    : kinematics_(kinematics),
      drive_(drive),
      events_(events),
      wheel_count_(static_cast<Eigen::Index>(kinematics.wheel_count())),
      limits_(limits),
      use_positions_(drive.reports_positions()),
      command_rad_s_(WheelVector::Zero(static_cast<Eigen::Index>(kinematics.wheel_count()))) {
  feedback_.wheel_count = static_cast<std::uint8_t>(wheel_count_);
  for (std::size_t i = 0; i < kMaxWheels; ++i) {
    impossible_speed_rad_s_[i] = kImpossibleSpeedFactor * limits.max_wheel_speed_rad_s[i];
  }
}

void Controller::LatchEStop(double time_s) {
  if (estop_) return;
  estop_ = true;
  EndPlan(PlanState::kCancelled, Reason::kEStopLatched, time_s);
  motion_.reset();
  Emit(LoopEventKind::kEStopLatched, time_s);
}

void Controller::ClearEStop(double time_s) {
  if (!estop_) return;
  estop_ = false;
  reason_ = Reason::kEStopCleared;  // stays still until a new motion command
  Emit(LoopEventKind::kEStopCleared, time_s);
}

bool Controller::CheckFeedback() {
  bool any = false;
  for (Eigen::Index i = 0; i < wheel_count_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double speed = feedback_.speed_rad_s[k];
    const double position = feedback_.position_rad[k];
    const bool valid = std::isfinite(speed) && std::abs(speed) <= impossible_speed_rad_s_[k] && std::isfinite(position);
    if (valid) {
      last_valid_position_rad_[k] = position;
      continue;
    }
    any = true;
    feedback_.speed_rad_s[k] = 0.0;
    feedback_.position_rad[k] = last_valid_position_rad_[k];
    feedback_.fault[k] = DriveFault::kInvalidFeedback;
  }
  return any;
}

void Controller::LatchInvalidValue(std::optional<WheelIndex> wheel, double time_s) {
  command_rad_s_.setZero();
  if (fault_) return;
  fault_ = true;
  EndPlan(PlanState::kAborted, Reason::kDriveFault, time_s);
  motion_.reset();
  fault_wheel_ = wheel ? static_cast<std::int8_t>(wheel->value) : std::int8_t{-1};
  fault_kind_ = DriveFault::kInvalidValue;
  Emit(LoopEventKind::kDriveFault, time_s, fault_wheel_, fault_kind_);
}

void Controller::Emit(LoopEventKind kind, double time_s, std::int8_t wheel, DriveFault fault, double value) {
  events_.TryPush(LoopEvent{kind, time_s, wheel, fault, value});  // full: dropped and counted by the ring
}

void Controller::Reject(const Command& command, double time_s) {
  ++rejected_commands_;
  Emit(LoopEventKind::kCommandRejected, time_s, -1, DriveFault::kNone, static_cast<double>(static_cast<int>(command.kind)));
}

bool Controller::ValidLimits(const LiveLimits& limits) const {
  if (limits.wheel_count != wheel_count_) return false;
  for (Eigen::Index i = 0; i < wheel_count_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!(limits.max_wheel_speed_rad_s[k] > 0.0) || !std::isfinite(limits.max_wheel_speed_rad_s[k])) return false;
    if (!(limits.max_accel_rad_s2[k] > 0.0) || !std::isfinite(limits.max_accel_rad_s2[k])) return false;
  }
  const MotionLimits& m = limits.motion;
  return m.stop_decel_rad_s2 > 0.0 && std::isfinite(m.stop_decel_rad_s2) && m.estop_decel_rad_s2 > 0.0 &&
         std::isfinite(m.estop_decel_rad_s2) && m.watchdog_s > 0.0 && std::isfinite(m.watchdog_s);
}

void Controller::AcceptMotion(const Command& command, double time_s, double received_s) {
  Motion motion;
  motion.frame = command.frame;
  motion.source = command.source;
  motion.received_s = received_s;
  if (command.kind == CommandKind::kTwist) {
    for (double v : command.twist) {
      if (!std::isfinite(v)) return Reject(command, time_s);
    }
    motion.kind = ActiveCommand::kTwist;
    motion.twist = command.twist;
  } else {
    if (command.wheel_count != wheel_count_) return Reject(command, time_s);
    motion.kind = ActiveCommand::kWheels;
    motion.frame = Frame::kBody;
    motion.wheel_speed_rad_s = FromArray(command.wheel_speed_rad_s, wheel_count_);
    if (!motion.wheel_speed_rad_s.allFinite()) return Reject(command, time_s);
    const BodyTwist twist = kinematics_.Forward(motion.wheel_speed_rad_s).twist;
    motion.twist = {twist.wz_rad_s, twist.vx_m_s, twist.vy_m_s};
  }
  motion_ = motion;
  reason_ = Reason::kNone;
}

void Controller::EndPlan(PlanState state, Reason reason, double time_s) {
  if (!plan_.active()) return;
  const std::uint64_t id = plan_.telemetry().id;
  plan_.End(state, reason);
  Emit(LoopEventKind::kPlanEnded, time_s, static_cast<std::int8_t>(reason), DriveFault::kNone, static_cast<double>(id));
}

void Controller::AcceptPlan(const Command& command, double time_s) {
  const motion::Trajectory* trajectory = command.trajectory;
  if (trajectory == nullptr || trajectory->size() < 2 || command.plan_id == 0) return Reject(command, time_s);
  EndPlan(PlanState::kCancelled, Reason::kPlanPreempted, time_s);  // a new plan replaces the running one
  Motion motion;
  motion.kind = ActiveCommand::kPlan;
  motion.frame = Frame::kWorld;
  motion.source = command.source;
  motion.received_s = time_s;
  motion_ = motion;
  reason_ = Reason::kNone;
  plan_.Start(command, time_s);
  plan_twist_W_ = WorldTwist{};
  Emit(LoopEventKind::kPlanStarted, time_s, -1, DriveFault::kNone, static_cast<double>(command.plan_id));
}

void Controller::Handle(const Command& command, double time_s, double received_s) {
  switch (command.kind) {
    case CommandKind::kTwist:
    case CommandKind::kWheels:
      if (estop_ || fault_ || shutdown_) return Reject(command, time_s);
      // Stale on arrival (the loop was stalled): its watchdog time is over.
      if (time_s - received_s >= limits_.motion.watchdog_s) return Reject(command, time_s);
      // A plan needs no re-sending; a stream of twists must not override it by accident.
      if (plan_.active() && !command.preempt) return Reject(command, time_s);
      AcceptMotion(command, time_s, std::min(received_s, time_s));
      if (motion_ && motion_->kind != ActiveCommand::kPlan) EndPlan(PlanState::kCancelled, Reason::kPlanPreempted, time_s);
      return;
    case CommandKind::kPlan:
      plan_.NoteReceived(command.plan_id);
      if (estop_ || fault_ || shutdown_) return Reject(command, time_s);
      return AcceptPlan(command, time_s);
    case CommandKind::kStop:
      EndPlan(PlanState::kCancelled, Reason::kStopRequested, time_s);
      if (motion_) {
        motion_.reset();
        reason_ = Reason::kStopRequested;
      } else if (reason_ == Reason::kNone) {
        reason_ = Reason::kStopRequested;
      }
      return;
    case CommandKind::kEStop:  // ControlLoop routes these to its latch; kept for direct users
      return LatchEStop(time_s);
    case CommandKind::kEStopClear:
      return ClearEStop(time_s);
    case CommandKind::kFaultClear: {
      const bool clear = drive_.ClearFaults();
      if (fault_ && clear) {
        ClearFault(time_s);
      } else if (fault_ && drive_.fault_reset_pending()) {
        reset_pending_ = true;  // Cycle() leaves fault mode when the drive has finished
      }
      return;
    }
    case CommandKind::kOdometryReset:
      odometry_.Reset(command.pose);
      return;
    case CommandKind::kSetLimits:
      if (!ValidLimits(command.limits)) return Reject(command, time_s);
      limits_ = command.limits;
      return;
    case CommandKind::kCommanderLost:
      if (motion_ && command.source != 0 && motion_->source == command.source) {
        EndPlan(PlanState::kCancelled, Reason::kCommanderDisconnected, time_s);
        motion_.reset();
        reason_ = Reason::kCommanderDisconnected;
        Emit(LoopEventKind::kCommanderLost, time_s, -1, DriveFault::kNone, static_cast<double>(command.source));
      }
      return;
  }
}

void Controller::RequestShutdown(double time_s) {
  shutdown_ = true;
  EndPlan(PlanState::kCancelled, Reason::kShutdown, time_s);
  motion_.reset();
}

WheelVector Controller::MotionTarget(const Motion& motion) const {
  if (motion.kind == ActiveCommand::kWheels) return motion.wheel_speed_rad_s;
  if (motion.kind == ActiveCommand::kPlan) return kinematics_.InverseWorld(plan_twist_W_, odometry_.pose().theta_rad);
  if (motion.frame == Frame::kWorld) {
    const WorldTwist twist_W{motion.twist[0], motion.twist[1], motion.twist[2]};
    return kinematics_.InverseWorld(twist_W, odometry_.pose().theta_rad);
  }
  return kinematics_.Inverse(BodyTwist{motion.twist[0], motion.twist[1], motion.twist[2]});
}

void Controller::LatchFault(const DriveFeedback& feedback, double time_s) {
  fault_ = true;
  EndPlan(PlanState::kAborted, Reason::kDriveFault, time_s);
  motion_.reset();
  fault_wheel_ = -1;
  fault_kind_ = DriveFault::kNone;
  for (Eigen::Index i = 0; i < wheel_count_; ++i) {
    if (feedback.fault[static_cast<std::size_t>(i)] != DriveFault::kNone) {
      fault_wheel_ = static_cast<std::int8_t>(i);
      fault_kind_ = feedback.fault[static_cast<std::size_t>(i)];
      break;
    }
  }
  if (fault_wheel_ < 0) fault_kind_ = DriveFault::kDriveError;  // a fault status without a wheel
  Emit(LoopEventKind::kDriveFault, time_s, fault_wheel_, fault_kind_);
}

void Controller::ClearFault(double time_s) {
  fault_ = false;
  reset_pending_ = false;
  fault_wheel_ = -1;
  fault_kind_ = DriveFault::kNone;
  reason_ = Reason::kNone;
  Emit(LoopEventKind::kFaultCleared, time_s);
}

void Controller::Cycle(double time_s, double dt_s, Telemetry& out) {
  // Read first: this cycle's command is computed from this cycle's feedback.
  const DriveStatus read_status = drive_.Read(feedback_, time_s, dt_s);
  const bool invalid_feedback = CheckFeedback();
  bool drive_fault = invalid_feedback || read_status == DriveStatus::kFault;
  for (Eigen::Index i = 0; i < wheel_count_; ++i) {
    drive_fault = drive_fault || feedback_.fault[static_cast<std::size_t>(i)] != DriveFault::kNone;
  }
  if (reset_pending_ && !drive_.fault_reset_pending()) {
    reset_pending_ = false;  // finished: clear if it worked, else the fault stays
    if (fault_ && !drive_fault) ClearFault(time_s);
  }
  if (drive_fault && !fault_) LatchFault(feedback_, time_s);  // zeroed below, in this very cycle

  // Odometry from this cycle's feedback, before the plan tracker reads the pose.
  measured_twist_ = kinematics_.Forward(FromArray(feedback_.speed_rad_s, wheel_count_)).twist;
  if (use_positions_) {
    // Encoders: the wheels' angle change over the cycle, not speed x dt.
    WheelVector delta_rad = WheelVector::Zero(wheel_count_);
    for (Eigen::Index i = 0; i < wheel_count_; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (have_positions_) delta_rad[i] = feedback_.position_rad[k] - previous_position_rad_[k];
      previous_position_rad_[k] = feedback_.position_rad[k];
    }
    have_positions_ = true;
    const BodyTwist moved = kinematics_.Forward(delta_rad).twist;  // body displacement over the cycle
    odometry_.Update(BodyTwist{moved.wz_rad_s / dt_s, moved.vx_m_s / dt_s, moved.vy_m_s / dt_s}, dt_s);
  } else {
    odometry_.Update(measured_twist_, dt_s);
  }

  // Planned motion: the progress monitor replaces the watchdog.
  if (motion_ && motion_->kind == ActiveCommand::kPlan) {
    const PlanTracker::Output tracked = plan_.Update(time_s, odometry_.pose());
    plan_twist_W_ = tracked.twist_W;
    if (tracked.ended) {
      motion_.reset();
      reason_ = tracked.reason;
      Emit(LoopEventKind::kPlanEnded, time_s, static_cast<std::int8_t>(tracked.reason), DriveFault::kNone,
           static_cast<double>(plan_.telemetry().id));
    }
  }
  // Watchdog: a motion command holds for watchdog_s after it arrived.
  if (motion_ && motion_->kind != ActiveCommand::kPlan && time_s - motion_->received_s >= limits_.motion.watchdog_s) {
    motion_.reset();
    reason_ = Reason::kWatchdogExpired;
    Emit(LoopEventKind::kWatchdogFired, time_s);
  }

  saturation_scale_ = 1.0;
  limiting_wheel_ = -1;
  const WheelVector previous_rad_s = command_rad_s_;
  if (fault_) {
    command_rad_s_.setZero();  // a faulty drive gets zero at once, no ramp
  } else {
    WheelVector target = WheelVector::Zero(wheel_count_);
    WheelVector max_step(wheel_count_);
    if (motion_) {
      // Saturate the target first so the ramp heads for a feasible point.
      const SaturatedWheelSpeeds saturated =
          DesaturateWheelSpeeds(MotionTarget(*motion_), FromArray(limits_.max_wheel_speed_rad_s, wheel_count_));
      if (!saturated.valid) LatchInvalidValue(saturated.limiting_wheel, time_s);
      target = saturated.wheel_speed_rad_s;
      saturation_scale_ = saturated.scale;
      if (saturated.limiting_wheel) limiting_wheel_ = static_cast<std::int8_t>(saturated.limiting_wheel->value);
      for (Eigen::Index i = 0; i < wheel_count_; ++i) {
        max_step[i] = limits_.max_accel_rad_s2[static_cast<std::size_t>(i)] * dt_s;
      }
    } else {
      const double decel = (estop_ || shutdown_) ? limits_.motion.estop_decel_rad_s2 : limits_.motion.stop_decel_rad_s2;
      max_step.setConstant(decel * dt_s);
    }
    const AccelLimitedWheelSpeeds limited = LimitWheelAcceleration(command_rad_s_, target, max_step);
    if (!limited.valid) LatchInvalidValue(limited.limiting_wheel, time_s);
    command_rad_s_ = limited.wheel_speed_rad_s;
    if (fault_) command_rad_s_.setZero();
  }
  // A drive that is not ready does not move: hold the ramp at zero, so that it
  // ramps up again when the drive comes back instead of getting a step.
  if (read_status == DriveStatus::kInactive) command_rad_s_.setZero();

  const DriveStatus write_status = drive_.Write(command_rad_s_, time_s, dt_s);
  backend_ok_ = write_status == DriveStatus::kOk && read_status == DriveStatus::kOk;
  if (write_status == DriveStatus::kInactive) command_rad_s_.setZero();
  // A fault found while writing (e.g. the TX queue stays full) is latched by
  // the next Read, which names the wheel; the drive zeroes its wheels itself.

  plan_.RecordWheels(command_rad_s_, previous_rad_s, FromArray(feedback_.speed_rad_s, wheel_count_), limits_, dt_s);
  FillTelemetry(time_s, out);
}

bool Controller::still() const { return (command_rad_s_.array() == 0.0).all(); }

void Controller::FillTelemetry(double time_s, Telemetry& out) const {
  const bool still_now = still();
  if (fault_) {
    out.mode = Mode::kFault;
    out.reason = Reason::kDriveFault;
  } else if (estop_) {
    out.mode = Mode::kEStop;
    out.reason = Reason::kEStopLatched;
  } else if (shutdown_) {
    out.mode = still_now ? Mode::kIdle : Mode::kStopping;
    out.reason = Reason::kShutdown;
  } else if (motion_) {
    out.mode = Mode::kMoving;
    out.reason = Reason::kNone;
  } else {
    out.mode = still_now ? Mode::kIdle : Mode::kStopping;
    out.reason = reason_;
  }
  out.estop = estop_;

  if (motion_) {
    out.command_kind = motion_->kind;
    out.command_frame = motion_->frame;
    out.command_twist = motion_->kind == ActiveCommand::kPlan
                            ? std::array<double, 3>{plan_twist_W_.wz_rad_s, plan_twist_W_.vx_m_s, plan_twist_W_.vy_m_s}
                            : motion_->twist;
    out.command_age_s = time_s - motion_->received_s;
    out.commander = motion_->source;
  } else {
    out.command_kind = ActiveCommand::kNone;
    out.command_frame = Frame::kBody;
    out.command_twist = {};
    out.command_age_s = 0.0;
    out.commander = 0;
  }

  out.twist = kinematics_.Forward(command_rad_s_).twist;
  out.saturation_scale = saturation_scale_;
  out.limiting_wheel = limiting_wheel_;
  out.wheel_count = static_cast<std::uint8_t>(wheel_count_);
  for (std::size_t i = 0; i < kMaxWheels; ++i) {
    WheelTelemetry& w = out.wheels[i];
    if (static_cast<Eigen::Index>(i) < wheel_count_) {
      w.command_rad_s = command_rad_s_[static_cast<Eigen::Index>(i)];
      w.measured_rad_s = feedback_.speed_rad_s[i];
      w.position_rad = feedback_.position_rad[i];
      w.limit_rad_s = limits_.max_wheel_speed_rad_s[i];
      w.fault = feedback_.fault[i];
      w.fault_detail = feedback_.fault_detail[i];
    } else {
      w = WheelTelemetry{};
    }
  }
  out.measured_twist = measured_twist_;
  out.pose = odometry_.pose();
  out.backend_ok = backend_ok_;
  out.rejected_commands = rejected_commands_;
  out.fault_wheel = fault_ ? fault_wheel_ : std::int8_t{-1};
  out.fault = fault_ ? fault_kind_ : DriveFault::kNone;
  out.plan_received_id = plan_.received_id();
  out.plan = plan_.telemetry();
  out.fault_reset_pending = reset_pending_;
  out.drive_state = drive_.lifecycle();
  drive_.ReadBusCounters(out.bus);
  out.odometry_source = use_positions_ ? OdometrySource::kWheelPositions : OdometrySource::kWheelSpeeds;
}

}  // namespace mecanumd
