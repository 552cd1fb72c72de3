#include "core/loop/trajectory_pool.hpp"

namespace mecanumd {

TrajectoryPool::TrajectoryPool(std::size_t slots, std::size_t capacity_samples) : capacity_(capacity_samples) {
  slots_.resize(slots);
  for (Slot& s : slots_) s.trajectory = std::make_unique<motion::Trajectory>(capacity_samples);
}

std::optional<TrajectoryPool::Lease> TrajectoryPool::Acquire(const Telemetry& t) {
  std::lock_guard lock(mutex_);
  const bool tracking = t.plan.state == PlanState::kRunning || t.plan.state == PlanState::kSettling;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    Slot& s = slots_[i];
    // Free: never used, or its command was handled and it is not the one tracked.
    const bool free = s.plan_id == 0 || (t.plan_received_id >= s.plan_id && !(tracking && t.plan.id == s.plan_id));
    if (!free) continue;
    s.plan_id = next_id_++;
    return Lease{s.trajectory.get(), s.plan_id, i};
  }
  return std::nullopt;
}

void TrajectoryPool::Abandon(const Lease& lease) {
  std::lock_guard lock(mutex_);
  if (lease.slot < slots_.size() && slots_[lease.slot].plan_id == lease.plan_id) slots_[lease.slot].plan_id = 0;
}

}  // namespace mecanumd
