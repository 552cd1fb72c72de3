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

#include <chrono>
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

/// A client's command budget: a token bucket refilled at `rate_per_s` with
/// room for `burst` messages, so one client cannot flood the command path
/// (and starve the others). Used on the client's strand only.
class CommandBudget {
 public:
  CommandBudget(double rate_per_s, int burst);
  /// Takes one message's token; false when the budget is spent.
  [[nodiscard]] bool TryTake(std::chrono::steady_clock::time_point now);

 private:
  double rate_per_s_;
  double burst_;
  double tokens_;
  std::optional<std::chrono::steady_clock::time_point> last_;
};

/// Messages over the budget are refused with "rate_limited" unparsed, except
/// short ones (this many bytes at most) that turn out to be "stop" or
/// "estop": a flooding client can always still stop the robot.
inline constexpr std::size_t kMaxOverBudgetStopBytes = 256;

class Protocol {
 public:
  /// `max_rate_hz`: the subscribe cap, min(200, loop rate).
  Protocol(CommandService& commands, double max_rate_hz);

  /// Dispatches one text message from client `source` (>= 1). Never throws:
  /// every failure becomes an error reply. Called on the client's strand;
  /// CommandService is thread-safe.
  /// `within_budget` false: the client's CommandBudget is spent (see
  /// kMaxOverBudgetStopBytes).
  [[nodiscard]] Outcome HandleText(std::string_view text, SourceId source, bool within_budget = true) const;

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
