#pragma once
// The one telemetry schema: GET /api/v1/state and the WebSocket "telemetry"
// message both come from TelemetryToJson, so they cannot drift apart.

#include "core/kinematics/kinematics.hpp"
#include "core/loop/telemetry.hpp"

#include <nlohmann/json.hpp>

#include <string_view>

namespace mecanumd::server {

[[nodiscard]] std::string_view ModeName(Mode mode);
[[nodiscard]] std::string_view ReasonName(Reason reason);        // "" for kNone
[[nodiscard]] std::string_view DriveFaultName(DriveFault fault); // "" for kNone
[[nodiscard]] std::string_view LoopEventName(LoopEventKind kind);

[[nodiscard]] nlohmann::json TwistToJson(const BodyTwist& twist);

/// The state object of the API contract (see docs/api.md), wheels named from
/// the kinematics, backend kind as given.
[[nodiscard]] nlohmann::json TelemetryToJson(const Telemetry& t, const ChassisKinematics& kinematics,
                                             std::string_view backend_kind);

}  // namespace mecanumd::server
