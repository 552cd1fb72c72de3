#include "core/loop/plan_submit.hpp"

namespace mecanumd {

SubmitPlanResult SubmitPlan(ControlLoop& loop, const motion::Plan& plan, PlanKind kind, SourceId source) {
  TrajectoryPool& pool = loop.trajectories();
  const auto lease = pool.Acquire(loop.ReadTelemetry());
  if (!lease) return {SubmitPlanStatus::kNoSlot, 0};
  try {
    lease->trajectory->Fill(plan.path, plan.profile, 1.0 / loop.rate_hz());
  } catch (...) {
    pool.Abandon(*lease);
    throw;
  }
  Command command;
  command.kind = CommandKind::kPlan;
  command.frame = Frame::kWorld;
  command.trajectory = lease->trajectory;
  command.plan_id = lease->plan_id;
  command.plan_kind = kind;
  command.source = source;
  if (!loop.TrySubmit(command)) {
    pool.Abandon(*lease);
    return {SubmitPlanStatus::kQueueFull, 0};
  }
  return {SubmitPlanStatus::kSubmitted, lease->plan_id};
}

}  // namespace mecanumd
