#include "server/edge/auth.hpp"

#include <cctype>

namespace mecanumd::server {

std::optional<std::string_view> BearerToken(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != kScheme[i]) return std::nullopt;
  }
  std::string_view token = authorization.substr(kScheme.size());
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  while (!token.empty() && blank(token.front())) token.remove_prefix(1);
  while (!token.empty() && blank(token.back())) token.remove_suffix(1);
  if (token.empty()) return std::nullopt;
  return token;
}

bool TokenMatches(std::string_view expected, std::string_view provided) {
  if (expected.empty()) return false;
  // Walk the whole guess whatever matches; fold the length difference in
  // instead of returning early.
  unsigned diff = expected.size() == provided.size() ? 0U : 1U;
  for (std::size_t i = 0; i < provided.size(); ++i) {
    diff |= static_cast<unsigned char>(expected[i % expected.size()]) ^ static_cast<unsigned char>(provided[i]);
  }
  volatile unsigned result = diff;  // keeps the compiler from short-circuiting
  return result == 0U;
}

}  // namespace mecanumd::server
