#include "server/edge/edge_policy.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>

namespace mecanumd::server {

namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

bool IsHostNameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '.' || c == '_';
}

std::optional<int> ParsePortText(std::string_view text) {
  int port = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), port);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || port < 1 || port > 65535) return std::nullopt;
  return port;
}

// Splits "host[:port]" / "[v6][:port]" into a normalised host and the port text.
std::optional<std::pair<std::string, std::string_view>> SplitHostPort(std::string_view s) {
  std::string host;
  std::string_view port;
  if (!s.empty() && s.front() == '[') {
    const std::size_t close = s.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    host = Lower(s.substr(1, close - 1));
    std::string_view rest = s.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return std::nullopt;
      port = rest.substr(1);
      if (port.empty()) return std::nullopt;
    }
    in6_addr v6{};
    if (inet_pton(AF_INET6, host.c_str(), &v6) != 1) return std::nullopt;
    return std::make_pair(host, port);
  }
  const std::size_t colon = s.find(':');
  host = Lower(s.substr(0, colon));
  if (colon != std::string_view::npos) {
    port = s.substr(colon + 1);
    if (port.empty()) return std::nullopt;
  }
  if (!host.empty() && host.back() == '.') host.pop_back();  // "robot.local." is "robot.local"
  if (host.empty() || !std::all_of(host.begin(), host.end(), IsHostNameChar)) return std::nullopt;
  return std::make_pair(host, port);
}

bool IsLoopbackLiteral(const std::string& host) {
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  return host == "::1";
}

bool IsLocalhostName(const std::string& host) {
  constexpr std::string_view kSuffix = ".localhost";
  return host == "localhost" ||
         (host.size() > kSuffix.size() && host.compare(host.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0);
}

bool IsInterfaceAddress(const std::string& address) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return false;
  bool found = false;
  for (ifaddrs* a = list; a != nullptr && !found; a = a->ifa_next) {
    if (a->ifa_addr == nullptr) continue;
    char text[INET6_ADDRSTRLEN] = {};
    if (a->ifa_addr->sa_family == AF_INET) {
      inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr, text, sizeof text);
    } else if (a->ifa_addr->sa_family == AF_INET6) {
      inet_ntop(AF_INET6, &reinterpret_cast<sockaddr_in6*>(a->ifa_addr)->sin6_addr, text, sizeof text);
    } else {
      continue;
    }
    found = address == text;
  }
  freeifaddrs(list);
  return found;
}

std::string Quoted(std::string_view s) {
  std::string out = "\"";
  for (char c : s.substr(0, 200)) out += (static_cast<unsigned char>(c) < 0x20 || c == '"') ? '?' : c;
  return out + (s.size() > 200 ? "...\"" : "\"");
}

}  // namespace

bool IsIpLiteral(const std::string& host) {
  in_addr v4{};
  in6_addr v6{};
  return inet_pton(AF_INET, host.c_str(), &v4) == 1 || inet_pton(AF_INET6, host.c_str(), &v6) == 1;
}

std::optional<ParsedOrigin> ParseOrigin(std::string_view origin) {
  const std::size_t sep = origin.find("://");
  if (sep == std::string_view::npos) return std::nullopt;
  ParsedOrigin out;
  out.scheme = Lower(origin.substr(0, sep));
  if (out.scheme != "http" && out.scheme != "https") return std::nullopt;
  const std::string_view authority = origin.substr(sep + 3);
  if (authority.find_first_of("/?#@ \t") != std::string_view::npos) return std::nullopt;
  const auto split = SplitHostPort(authority);
  if (!split) return std::nullopt;
  out.host = split->first;
  if (split->second.empty()) {
    out.port = out.scheme == "https" ? 443 : 80;
  } else {
    const auto port = ParsePortText(split->second);
    if (!port) return std::nullopt;
    out.port = *port;
  }
  return out;
}

std::optional<std::string> HostOfHeader(std::string_view host_header) {
  while (!host_header.empty() && (host_header.front() == ' ' || host_header.front() == '\t')) host_header.remove_prefix(1);
  while (!host_header.empty() && (host_header.back() == ' ' || host_header.back() == '\t')) host_header.remove_suffix(1);
  const auto split = SplitHostPort(host_header);
  if (!split) return std::nullopt;
  if (!split->second.empty() && !ParsePortText(split->second)) return std::nullopt;
  return split->first;
}

EdgePolicy::EdgePolicy(EdgePolicySettings settings) : settings_(std::move(settings)), http_port_(settings_.http_port) {
  for (const auto& h : settings_.allowed_hosts) {
    std::string host = Lower(h);
    if (!host.empty() && host.back() == '.') host.pop_back();
    allowed_hosts_.push_back(std::move(host));
  }
  for (auto& name : settings_.machine_names) name = Lower(name);
  for (const auto& o : settings_.allowed_origins) {
    if (auto parsed = ParseOrigin(o)) allowed_origins_.push_back(std::move(*parsed));  // the config checked the form
  }
  if (!settings_.is_local_address) settings_.is_local_address = [](const std::string&) { return false; };
}

EdgePolicy EdgePolicy::ForThisMachine(std::vector<std::string> allowed_hosts, std::vector<std::string> allowed_origins,
                                      int http_port) {
  EdgePolicySettings s;
  s.allowed_hosts = std::move(allowed_hosts);
  s.allowed_origins = std::move(allowed_origins);
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) == 0 && name[0] != '\0') {
    const std::string host = Lower(name);
    s.machine_names.push_back(host);
    if (host.find('.') == std::string::npos) s.machine_names.push_back(host + ".local");  // mDNS
  }
  s.is_local_address = IsInterfaceAddress;
  s.http_port = http_port;
  return EdgePolicy(std::move(s));
}

bool EdgePolicy::IsAllowedHostName(const std::string& host) const {
  return IsLocalhostName(host) || std::find(settings_.machine_names.begin(), settings_.machine_names.end(), host) != settings_.machine_names.end() ||
         std::find(allowed_hosts_.begin(), allowed_hosts_.end(), host) != allowed_hosts_.end();
}

bool EdgePolicy::IsOwnHost(const std::string& host) const {
  if (IsIpLiteral(host)) return IsLoopbackLiteral(host) || settings_.is_local_address(host);
  return IsAllowedHostName(host);
}

std::optional<ApiError> EdgePolicy::CheckHost(std::optional<std::string_view> host_header) const {
  if (!host_header) return std::nullopt;
  const auto host = HostOfHeader(*host_header);
  if (host && (IsIpLiteral(*host) || IsAllowedHostName(*host))) return std::nullopt;
  ApiError e;
  e.status = 421;
  e.code = "host_not_allowed";
  e.field = "Host";
  e.message = "The Host header " + Quoted(*host_header) +
              " is not a name of this server (a DNS-rebinding guard). Reach it by IP address, localhost or its host name, "
              "or add the name to server.allowed_hosts (or MECANUMD_ALLOWED_HOSTS, or --allowed-host) and restart.";
  return e;
}

std::optional<ApiError> EdgePolicy::CheckOrigin(std::optional<std::string_view> origin_header, std::string_view what) const {
  if (!origin_header) return std::nullopt;
  if (const auto origin = ParseOrigin(*origin_header)) {
    for (const auto& allowed : allowed_origins_) {
      if (allowed.scheme == origin->scheme && allowed.host == origin->host && allowed.port == origin->port) return std::nullopt;
    }
    if (origin->scheme == "http" && origin->port == http_port_.load() && IsOwnHost(origin->host)) return std::nullopt;
  }
  ApiError e;
  e.status = 403;
  e.code = "origin_not_allowed";
  e.field = "Origin";
  e.message = std::string(what) + " comes from a web page at " + Quoted(*origin_header) +
              ", which is not this server's dashboard (a cross-site request guard). Add the origin to server.allowed_origins "
              "(or MECANUMD_ALLOWED_ORIGINS, or --allowed-origin) and restart if that page should control the robot.";
  return e;
}

}  // namespace mecanumd::server
