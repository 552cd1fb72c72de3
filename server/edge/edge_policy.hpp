#pragma once
// Who may talk to the API from a browser: the Host check (against DNS
// rebinding) and the Origin check (against cross-site requests and
// cross-site WebSockets). One policy, used by REST and the WebSocket upgrade.
//
// Host: accepted when it is an IP literal, localhost (or *.localhost), one of
// the machine's host names, or in server.allowed_hosts. A rebinding attack
// needs a name the attacker controls, so IP literals are safe here.
// Origin: absent is accepted (curl, scripts and other non-browser clients
// send none). Present, it must be one of the server's own origins,
// http://H:HTTP_PORT with H localhost, a loopback or local interface address,
// a machine host name or an allowed host, or be listed in
// server.allowed_origins. "null" (sandboxed frames, file: pages) is refused.

#include "server/api_error.hpp"

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mecanumd::server {

struct EdgePolicySettings {
  std::vector<std::string> allowed_hosts;    ///< server.allowed_hosts (names, any case)
  std::vector<std::string> allowed_origins;  ///< server.allowed_origins ("http://robot.local:8080")
  std::vector<std::string> machine_names;    ///< the machine's own host names
  /// True if an IP address (textual, no brackets) belongs to this machine.
  /// Called only for Origin headers that carry an IP literal.
  std::function<bool(const std::string&)> is_local_address;
  int http_port{8080};
};

/// An origin split into parts, normalised (lower case, default port filled in).
struct ParsedOrigin {
  std::string scheme;  ///< "http" or "https"
  std::string host;    ///< IPv6 without brackets
  int port{0};
};

/// Parses "scheme://host[:port]" (no path, no user info); nullopt otherwise.
[[nodiscard]] std::optional<ParsedOrigin> ParseOrigin(std::string_view origin);

/// The host part of a Host header value ("name:port", "[v6]:port"), lower
/// case, trailing dot removed; nullopt when malformed.
[[nodiscard]] std::optional<std::string> HostOfHeader(std::string_view host_header);

[[nodiscard]] bool IsIpLiteral(const std::string& host);

class EdgePolicy {
 public:
  explicit EdgePolicy(EdgePolicySettings settings);

  /// The policy of this machine: its host name (and NAME.local), its interface
  /// addresses (read when needed, so an address obtained later by DHCP counts).
  [[nodiscard]] static EdgePolicy ForThisMachine(std::vector<std::string> allowed_hosts,
                                                 std::vector<std::string> allowed_origins, int http_port);

  /// The HTTP port actually bound (after --port 0); any thread.
  void SetHttpPort(int port) { http_port_.store(port); }

  /// nullopt if the Host header value is acceptable (an absent header, as
  /// from HTTP/1.0 clients, is); otherwise a 421 host_not_allowed.
  [[nodiscard]] std::optional<ApiError> CheckHost(std::optional<std::string_view> host_header) const;

  /// nullopt if the Origin header is absent or allowed; otherwise a 403
  /// origin_not_allowed. `what` says what was refused ("this request", "the WebSocket").
  [[nodiscard]] std::optional<ApiError> CheckOrigin(std::optional<std::string_view> origin_header,
                                                    std::string_view what = "This request") const;

  [[nodiscard]] const std::vector<std::string>& machine_names() const { return settings_.machine_names; }

 private:
  [[nodiscard]] bool IsAllowedHostName(const std::string& host) const;
  [[nodiscard]] bool IsOwnHost(const std::string& host) const;

  EdgePolicySettings settings_;
  std::vector<std::string> allowed_hosts_;               // lower case
  std::vector<ParsedOrigin> allowed_origins_;            // parsed
  std::atomic<int> http_port_;
};

}  // namespace mecanumd::server
