#pragma once
// Off the loop: hand a finished plan to the loop through the one command
// path. Samples the plan at the loop period into a free TrajectoryPool slot
// and submits a kPlan command pointing at it. Not RT (the sampling is the
// heavy part and runs on the caller's thread).

#include "core/loop/control_loop.hpp"
#include "core/motion/planner.hpp"

#include <cstdint>

namespace mecanumd {

enum class SubmitPlanStatus : std::uint8_t {
  kSubmitted,
  kNoSlot,     ///< every trajectory slot is still referenced by the loop
  kQueueFull,  ///< the command queue is full
};

struct SubmitPlanResult {
  SubmitPlanStatus status{SubmitPlanStatus::kSubmitted};
  std::uint64_t plan_id{0};
};

/// Callers planning from several threads must serialise calls (see TrajectoryPool).
/// Throws motion::MotionError "plan_too_long" when the plan does not fit a slot.
[[nodiscard]] SubmitPlanResult SubmitPlan(ControlLoop& loop, const motion::Plan& plan, PlanKind kind, SourceId source);

}  // namespace mecanumd
