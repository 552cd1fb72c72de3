#include "server/ws/ws_upgrade.hpp"

#include <cctype>

namespace mecanumd::server::ws {

namespace {

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string PercentDecode(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      const int hi = HexValue(s[i + 1]);
      const int lo = HexValue(s[i + 2]);
      if (hi >= 0 && lo >= 0) {
        out.push_back(static_cast<char>(hi * 16 + lo));
        i += 2;
        continue;
      }
    }
    out.push_back(s[i] == '+' ? ' ' : s[i]);
  }
  return out;
}

}  // namespace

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
      out.token = eq == std::string_view::npos ? std::string() : PercentDecode(pair.substr(eq + 1));
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return out;
}

std::optional<std::string> BearerToken(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != kScheme[i]) return std::nullopt;
  }
  std::string_view token = authorization.substr(kScheme.size());
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  while (!token.empty() && (token.back() == ' ' || token.back() == '\t')) token.remove_suffix(1);
  if (token.empty()) return std::nullopt;
  return std::string(token);
}

bool ConstantTimeEquals(std::string_view given, std::string_view expected) {
  // Walk the whole guess whatever matches; the length difference is folded
  // into the result instead of returning early.
  unsigned char diff = static_cast<unsigned char>(given.size() != expected.size());
  for (std::size_t i = 0; i < given.size(); ++i) {
    const unsigned char e = expected.empty() ? 0 : static_cast<unsigned char>(expected[i % expected.size()]);
    diff = static_cast<unsigned char>(diff | (static_cast<unsigned char>(given[i]) ^ e));
  }
  return diff == 0;
}

UpgradeVerdict CheckUpgrade(const UpgradeRequest& request, const std::optional<std::string>& token) {
  const UpgradeTarget target = ParseTarget(request.target);
  if (target.path != kWsPath) return UpgradeVerdict::kNotFound;
  if (!request.is_websocket_upgrade) return UpgradeVerdict::kNotUpgrade;
  if (token) {
    std::optional<std::string> given = BearerToken(request.authorization);
    if (!given) given = target.token;
    if (!given || !ConstantTimeEquals(*given, *token)) return UpgradeVerdict::kUnauthorized;
  }
  return UpgradeVerdict::kAccept;
}

}  // namespace mecanumd::server::ws
