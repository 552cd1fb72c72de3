#pragma once
// Percent-decoding of one query-string name or value (REST query parameters,
// the WebSocket upgrade's ?token=).

#include <optional>
#include <string>
#include <string_view>

namespace mecanumd::server {

/// '+' is a space (as in forms), %XX the byte XX; nullopt when a '%' is not
/// followed by two hex digits.
[[nodiscard]] std::optional<std::string> PercentDecode(std::string_view s);

}  // namespace mecanumd::server
