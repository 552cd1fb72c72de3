#include "server/ws/ws_upgrade.hpp"

#include "server/edge/auth.hpp"
#include "server/percent_decode.hpp"
#include "server/request_json.hpp"

#include <cctype>

namespace mecanumd::server::ws {

UpgradeTarget ParseTarget(std::string_view target) {
  UpgradeTarget out;
  const std::size_t q = target.find('?');
  out.path = std::string(target.substr(0, q));
  if (q == std::string_view::npos) return out;
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const std::size_t eq = pair.find('=');
    if (pair.substr(0, eq) == "token") {
      // A bad escape keeps the value as sent (it then matches no token, or the token as written).
      const std::string_view value = eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1);
      out.token = PercentDecode(value).value_or(std::string(value));
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return out;
}

std::optional<ApiError> CheckUpgrade(const UpgradeRequest& request, const std::optional<std::string>& token,
                                     const EdgePolicy* edge) {
  const UpgradeTarget target = ParseTarget(request.target);
  if (target.path != kWsPath) {
    return MakeError(404, "not_found", "No WebSocket endpoint here: the path is " + std::string(kWsPath) + ".");
  }
  if (edge != nullptr) {
    if (auto refused = edge->CheckHost(request.host)) return refused;
    if (auto refused = edge->CheckOrigin(request.origin, "This WebSocket")) return refused;
  }
  if (!request.is_websocket_upgrade) {
    return MakeError(426, "upgrade_required", "This endpoint needs a WebSocket upgrade request.");
  }
  if (token) {
    std::optional<std::string_view> given = BearerToken(request.authorization);
    if (!given && target.token) given = std::string_view(*target.token);
    if (!given || !TokenMatches(*token, *given)) {
      return MakeError(401, "unauthorized", "A valid token is required: send \"Authorization: Bearer <token>\" or ?token=<token>.");
    }
  }
  return std::nullopt;
}

}  // namespace mecanumd::server::ws
