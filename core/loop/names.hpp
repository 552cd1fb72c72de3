#pragma once
// The one mapping from the loop's enums to the snake_case names the API, the
// metrics and the logs use. Strings exist only at these edges.

#include "core/drive/drive.hpp"
#include "core/loop/telemetry.hpp"

#include <string_view>

namespace mecanumd {

[[nodiscard]] std::string_view ModeName(Mode mode);
[[nodiscard]] std::string_view ReasonName(Reason reason);         ///< "" for kNone (null in JSON)
[[nodiscard]] std::string_view PlanStateName(PlanState state);
[[nodiscard]] std::string_view PlanKindName(PlanKind kind);
[[nodiscard]] std::string_view DriveFaultName(DriveFault fault);  ///< "" for kNone (null in JSON)
[[nodiscard]] std::string_view LoopEventName(LoopEventKind kind);

}  // namespace mecanumd
