#pragma once
// The checks of an upgrade request to /api/v1/ws, before any WebSocket byte:
// path, token (Authorization: Bearer or ?token=, compared in constant time)
// and capacity. Pure functions; the Beast session answers the HTTP status.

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

/// The token of an "Authorization: Bearer <token>" header value (scheme case-insensitive).
[[nodiscard]] std::optional<std::string> BearerToken(std::string_view authorization);

/// Compares without an early exit, so the time does not reveal how much of a guess was right.
[[nodiscard]] bool ConstantTimeEquals(std::string_view given, std::string_view expected);

enum class UpgradeVerdict { kAccept, kNotFound, kNotUpgrade, kUnauthorized };

struct UpgradeRequest {
  std::string_view target;
  std::string_view authorization;  ///< empty if absent
  bool is_websocket_upgrade{false};
};

/// The decision for everything but capacity (which needs the live client count).
[[nodiscard]] UpgradeVerdict CheckUpgrade(const UpgradeRequest& request, const std::optional<std::string>& token);

}  // namespace mecanumd::server::ws
