#pragma once
// The one token check of the API, used by REST (Authorization header) and the
// WebSocket upgrade (Authorization header or ?token=).

#include <optional>
#include <string_view>

namespace mecanumd::server {

/// The token of an "Authorization: Bearer <token>" header value (scheme
/// case-insensitive, surrounding blanks ignored); nullopt for another scheme
/// or an empty token. The view points into `authorization`.
[[nodiscard]] std::optional<std::string_view> BearerToken(std::string_view authorization);

/// True when `provided` equals `expected`, in time that depends only on the
/// length of `provided` (never on where the first difference is, nor on the
/// expected token's length). An empty `expected` (no token configured) never
/// matches.
[[nodiscard]] bool TokenMatches(std::string_view expected, std::string_view provided);

}  // namespace mecanumd::server
