#pragma once
// The WebSocket protocol of /api/v1/ws, without any transport: one dispatch
// of a client's text message (parse, validate, call CommandService) and the
// builders of every server message. The Beast session (ws_server.cpp) only
// moves the strings this file produces. See docs/websocket.md.

#include "core/kinematics/kinematics.hpp"
#include "core/loop/command.hpp"
#include "core/loop/telemetry.hpp"
#include "server/api_error.hpp"
#include "server/command_service.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace mecanumd::server::ws {

inline constexpr double kMinSubscribeRate_hz = 1.0;
inline constexpr double kMaxSubscribeRate_hz = 200.0;
inline constexpr double kDefaultSubscribeRate_hz = 50.0;

/// What a client message asks of its session besides the reply.
enum class SubscriptionChange { kNone, kSubscribe, kUnsubscribe };

struct Outcome {
  std::optional<std::string> reply;  ///< ack / error / pong to queue (never dropped)
  SubscriptionChange subscription{SubscriptionChange::kNone};
  double rate_hz{0.0};               ///< kSubscribe: the effective rate (capped at the loop rate)
  bool motion_accepted{false};       ///< an accepted twist/wheels: this client may be the commander
};

class Protocol {
 public:
  /// `max_rate_hz`: the subscribe cap, min(200, loop rate).
  Protocol(CommandService& commands, double max_rate_hz);

  /// Dispatches one text message from client `source` (>= 1). Never throws:
  /// every failure becomes an error reply. Called on the client's strand;
  /// CommandService is thread-safe.
  [[nodiscard]] Outcome HandleText(std::string_view text, SourceId source) const;

  [[nodiscard]] double max_rate_hz() const { return max_rate_hz_; }

 private:
  CommandService& commands_;
  double max_rate_hz_;
};

/// {"type":"hello","api":"v1","version","wheels":[names],"loop_rate_hz","client_id","max_rate_hz","max_message_bytes"}
[[nodiscard]] std::string HelloMessage(const ChassisKinematics& kinematics, double loop_rate_hz, SourceId client_id,
                                       double max_rate_hz, int max_message_bytes);

/// {"type":"error","code","message","id"[,"field"]}; `id` null when the message had none.
[[nodiscard]] std::string ErrorMessage(const ApiError& error, const nlohmann::json& id);

/// {"type":"telemetry", ...TelemetryToJson}: the fields of GET /api/v1/state plus "type".
[[nodiscard]] std::string TelemetryMessage(const Telemetry& telemetry, const ChassisKinematics& kinematics,
                                           std::string_view backend_kind);

/// The error a binary frame gets (the protocol is JSON text only).
[[nodiscard]] ApiError BinaryFrameError();

}  // namespace mecanumd::server::ws
