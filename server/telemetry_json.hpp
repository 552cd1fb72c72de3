#pragma once
// The one telemetry schema: GET /api/v1/state and the WebSocket "telemetry"
// message both come from TelemetryToJson, so they cannot drift apart.

#include "core/kinematics/kinematics.hpp"
#include "core/loop/names.hpp"
#include "core/loop/telemetry.hpp"

#include <nlohmann/json.hpp>

#include <string_view>

namespace mecanumd::server {

using mecanumd::DriveFaultName;
using mecanumd::LoopEventName;
using mecanumd::ModeName;
using mecanumd::ReasonName;

[[nodiscard]] nlohmann::json TwistToJson(const BodyTwist& twist);

/// The "plan" object of the state, the telemetry and GET /api/v1/motion:
/// the running plan or the last one and how it ended; null before the first.
[[nodiscard]] nlohmann::json PlanToJson(const Telemetry& telemetry);

/// The state object of the API contract (see docs/api.md), wheels named from
/// the kinematics, backend kind as given.
[[nodiscard]] nlohmann::json TelemetryToJson(const Telemetry& t, const ChassisKinematics& kinematics,
                                             std::string_view backend_kind);

}  // namespace mecanumd::server
