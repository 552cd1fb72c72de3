#include "server/ws/ws_protocol.hpp"

#include "server/request_json.hpp"
#include "server/telemetry_json.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>
#include <utility>
#include <variant>

namespace mecanumd::server::ws {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxIdChars = 128;

ApiError Error(std::string code, std::string message, std::optional<std::string> field = std::nullopt) {
  return MakeError(400, std::move(code), std::move(message), std::move(field));
}

/// Thrown inside the dispatch only; HandleText turns it into the reply.
struct DispatchError {
  ApiError error;
};

void RefuseOtherFields(const json& msg, std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : msg.items()) {
    if (key == "type" || key == "id") continue;
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list;
    for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string("\"") + std::string(a) + "\"";
    throw DispatchError{Error("unknown_field",
                              "Field \"" + key + "\" is not part of this message" +
                                  (list.empty() ? std::string(" (it takes only \"type\" and \"id\").")
                                                : " (allowed besides \"type\" and \"id\": " + list + ")."),
                              key)};
  }
}

double SubscribeRate(const json& msg, double max_rate_hz) {
  RefuseOtherFields(msg, {"rate_hz"});
  if (!msg.contains("rate_hz")) return std::min(kDefaultSubscribeRate_hz, max_rate_hz);
  const json& v = msg.at("rate_hz");
  if (!v.is_number()) {
    throw DispatchError{Error("invalid_type", "Field \"rate_hz\" must be a number, got " + TypeName(v) + " " + Quote(v) + ".", "rate_hz")};
  }
  const double rate = v.get<double>();
  if (!std::isfinite(rate) || rate < kMinSubscribeRate_hz || rate > kMaxSubscribeRate_hz) {
    throw DispatchError{Error("out_of_range",
                              "Field \"rate_hz\" must be between " + FormatNumber(kMinSubscribeRate_hz) + " and " +
                                  FormatNumber(kMaxSubscribeRate_hz) + " Hz, got " + Quote(v) + ".",
                              "rate_hz")};
  }
  return std::min(rate, max_rate_hz);
}

json Ack(const json& id) { return {{"type", "ack"}, {"id", id}}; }

template <typename T>
const T& Unwrap(const Result<T>& result) {
  if (const ApiError* e = std::get_if<ApiError>(&result)) throw DispatchError{*e};
  return std::get<T>(result);
}

// The body CommandService reads: the message without the envelope.
json Body(const json& msg) {
  json body = msg;
  body.erase("type");
  body.erase("id");
  return body;
}

}  // namespace

CommandBudget::CommandBudget(double rate_per_s, int burst)
    : rate_per_s_(rate_per_s), burst_(static_cast<double>(std::max(1, burst))), tokens_(burst_) {}

bool CommandBudget::TryTake(std::chrono::steady_clock::time_point now) {
  if (last_) tokens_ = std::min(burst_, tokens_ + std::chrono::duration<double>(now - *last_).count() * rate_per_s_);
  last_ = now;
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

Protocol::Protocol(CommandService& commands, double max_rate_hz) : commands_(commands), max_rate_hz_(max_rate_hz) {}

namespace {

ApiError RateLimited() {
  ApiError e = MakeError(429, "rate_limited",
                         "This client sends messages faster than its budget (websocket.max_commands_per_s, burst "
                         "websocket.max_command_burst); this message was not executed. \"stop\" and \"estop\" always are.");
  return e;
}

}  // namespace

Outcome Protocol::HandleText(std::string_view text, SourceId source, bool within_budget) const {
  Outcome out;
  json id = nullptr;
  try {
    if (!within_budget && text.size() > kMaxOverBudgetStopBytes) throw DispatchError{RateLimited()};
    // The REST body parser: same depth limit, same errors (invalid_json with
    // the parser's position, not_finite for a number overflowing a double).
    json msg;
    try {
      msg = ParseBody(text);
    } catch (const RequestError& e) {
      throw DispatchError{e.error()};
    }
    if (!msg.is_object()) {
      throw DispatchError{Error("invalid_body", "A message must be a JSON object with a \"type\", got " + TypeName(msg) + " " + Quote(msg) + ".")};
    }
    if (msg.contains("id")) {
      const json& v = msg.at("id");
      const bool ok = v.is_number() || (v.is_string() && v.get_ref<const std::string&>().size() <= kMaxIdChars);
      if (!ok) {
        throw DispatchError{Error("invalid_type",
                                  "Field \"id\" must be a number or a string of at most " + std::to_string(kMaxIdChars) +
                                      " characters, got " + TypeName(v) + " " + Quote(v) + ".",
                                  "id")};
      }
      id = v;
    }
    if (!msg.contains("type")) {
      throw DispatchError{Error("missing_field", "Field \"type\" is required (\"subscribe\", \"twist\", \"ping\", ...).", "type")};
    }
    const json& type_value = msg.at("type");
    if (!type_value.is_string()) {
      throw DispatchError{Error("invalid_type", "Field \"type\" must be a string, got " + TypeName(type_value) + " " + Quote(type_value) + ".", "type")};
    }
    const std::string& type = type_value.get_ref<const std::string&>();
    const bool has_id = !id.is_null();
    if (!within_budget && type != "stop" && type != "estop") throw DispatchError{RateLimited()};

    if (type == "ping") {
      RefuseOtherFields(msg, {});
      out.reply = json{{"type", "pong"}, {"id", id}}.dump();
    } else if (type == "subscribe") {
      out.rate_hz = SubscribeRate(msg, max_rate_hz_);
      out.subscription = SubscriptionChange::kSubscribe;
      if (has_id) {
        json ack = Ack(id);
        ack["rate_hz"] = out.rate_hz;
        out.reply = ack.dump();
      }
    } else if (type == "unsubscribe") {
      RefuseOtherFields(msg, {});
      out.subscription = SubscriptionChange::kUnsubscribe;
      if (has_id) out.reply = Ack(id).dump();
    } else if (type == "twist" || type == "wheels") {
      const json body = Body(msg);
      // A copy: Unwrap returns into the temporary Result, which dies with this statement.
      const MotionReply reply =
          Unwrap(type == "twist" ? commands_.Twist(body, source) : commands_.Wheels(body, source));
      out.motion_accepted = true;
      if (has_id) {
        json ack = Ack(id);
        ack.update(reply.ToJson());
        out.reply = ack.dump();
      }
    } else if (type == "goto" || type == "path") {
      // Planned motion: the reply (ack) carries the plan id and duration.
      const json body = Body(msg);
      const auto result = type == "goto" ? commands_.motion().Goto(body, source, /*wait_for_rest=*/false)
                                         : commands_.motion().Path(body, source, /*wait_for_rest=*/false);
      if (const ApiError* e = std::get_if<ApiError>(&result)) throw DispatchError{*e};
      out.motion_accepted = true;
      if (has_id) {
        json ack = Ack(id);
        ack.update(std::get<json>(result));
        out.reply = ack.dump();
      }
    } else if (type == "plan") {
      // The plan without moving: always answered (that is its point).
      const auto result = commands_.motion().Preview(Body(msg));
      if (const ApiError* e = std::get_if<ApiError>(&result)) throw DispatchError{*e};
      json reply = std::get<json>(result);
      reply["type"] = "plan";
      reply["id"] = id;
      out.reply = reply.dump();
    } else if (type == "motion") {
      RefuseOtherFields(msg, {});
      json reply = commands_.motion().State();
      reply["type"] = "motion";
      reply["id"] = id;
      out.reply = reply.dump();
    } else if (type == "stop" || type == "estop" || type == "estop_clear") {
      RefuseOtherFields(msg, {});
      if (type == "stop") {
        (void)Unwrap(commands_.Stop(source));
      } else if (type == "estop") {
        (void)Unwrap(commands_.EStop(source));
      } else {
        (void)Unwrap(commands_.EStopClear(source));
      }
      if (has_id) out.reply = Ack(id).dump();
    } else {
      throw DispatchError{Error("unknown_type",
                                "Field \"type\" must be one of \"subscribe\", \"unsubscribe\", \"twist\", \"wheels\", \"goto\", "
                                "\"path\", \"plan\", \"motion\", \"stop\", \"estop\", \"estop_clear\", \"ping\", got " + Quote(type_value) + ".",
                                "type")};
    }
  } catch (const DispatchError& e) {
    out = Outcome{};
    out.reply = ErrorMessage(e.error, id);
  } catch (const std::exception& e) {
    // The one catch of the WebSocket dispatch: anything unexpected is answered, never silent.
    out = Outcome{};
    ApiError internal = Error("internal_error", std::string("The server failed to handle the message: ") + e.what());
    internal.status = 500;
    out.reply = ErrorMessage(internal, id);
  }
  return out;
}

std::string HelloMessage(const ChassisKinematics& kinematics, double loop_rate_hz, SourceId client_id, double max_rate_hz,
                         int max_message_bytes) {
  json wheels = json::array();
  for (std::size_t i = 0; i < kinematics.wheel_count(); ++i) wheels.push_back(kinematics.wheels()[i].name);
  return json{{"type", "hello"},
              {"api", "v1"},
              {"version", MECANUMD_VERSION},
              {"wheels", wheels},
              {"loop_rate_hz", loop_rate_hz},
              {"client_id", client_id},
              {"max_rate_hz", max_rate_hz},
              {"max_message_bytes", max_message_bytes}}
      .dump();
}

std::string ErrorMessage(const ApiError& error, const json& id) {
  json j{{"type", "error"}, {"code", error.code}, {"message", error.message}, {"id", id}};
  if (error.field) j["field"] = *error.field;
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string TelemetryMessage(const Telemetry& telemetry, const ChassisKinematics& kinematics, std::string_view backend_kind) {
  json j = TelemetryToJson(telemetry, kinematics, backend_kind);
  j["type"] = "telemetry";
  return j.dump();
}

ApiError BinaryFrameError() {
  return Error("binary_not_supported", "Binary frames are not part of the protocol: send JSON text frames.");
}

}  // namespace mecanumd::server::ws
