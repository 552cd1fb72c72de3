#pragma once
// The one error shape of the API: {"error":{"code","message","field"}}.
// REST answers it with `status`; the WebSocket sends {"type":"error","code","message","id"}.

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace mecanumd::server {

struct ApiError {
  int status{400};        ///< HTTP status (the WebSocket ignores it)
  std::string code;       ///< snake_case, stable: "invalid_type", "out_of_range", ...
  std::string message;    ///< a sentence a person understands, naming the rule and the value received
  std::optional<std::string> field;  ///< the offending field ("vx", "wheel_speed_rad_s/2"), if any

  [[nodiscard]] nlohmann::json ToJson() const {
    return {{"error", {{"code", code}, {"message", message}, {"field", field ? nlohmann::json(*field) : nlohmann::json(nullptr)}}}};
  }
};

}  // namespace mecanumd::server
