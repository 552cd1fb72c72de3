#pragma once
// The checks of an upgrade request to /api/v1/ws, before any WebSocket byte:
// path, Host and Origin (the same EdgePolicy as REST), that it is an upgrade,
// and the token (Authorization: Bearer or ?token=, the same check as REST).
// Pure functions; the Beast session answers the HTTP status.

#include "server/api_error.hpp"
#include "server/edge/edge_policy.hpp"

#include <optional>
#include <string>
#include <string_view>

namespace mecanumd::server::ws {

inline constexpr std::string_view kWsPath = "/api/v1/ws";

struct UpgradeTarget {
  std::string path;                  ///< the target without the query
  std::optional<std::string> token;  ///< the percent-decoded ?token= value, if any
};

/// Splits "/api/v1/ws?token=abc&x=1" into path and token.
[[nodiscard]] UpgradeTarget ParseTarget(std::string_view target);

struct UpgradeRequest {
  std::string_view target;
  std::string_view authorization;         ///< empty if absent
  std::optional<std::string_view> host;   ///< the Host header, if present
  std::optional<std::string_view> origin; ///< the Origin header, if present (browsers always send it)
  bool is_websocket_upgrade{false};
};

/// The decision for everything but capacity (which needs the live client
/// count): nullopt to accept, else the refusal (404 not_found, 421
/// host_not_allowed, 403 origin_not_allowed, 426 upgrade_required, 401
/// unauthorized, in that order). `edge` null: no Host/Origin checks.
[[nodiscard]] std::optional<ApiError> CheckUpgrade(const UpgradeRequest& request, const std::optional<std::string>& token,
                                                   const EdgePolicy* edge);

}  // namespace mecanumd::server::ws
