#include "server/http/router.hpp"

#include "server/edge/auth.hpp"
#include "server/request_json.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>

namespace mecanumd::server {

using nlohmann::json;

namespace {

thread_local std::string_view t_current_route;

// The media type of a Content-Type header: parameters ("; charset=utf-8") and
// spaces dropped, lower case.
std::string MediaType(const std::string& content_type) {
  std::string media = content_type.substr(0, content_type.find(';'));
  media.erase(std::remove_if(media.begin(), media.end(), [](unsigned char c) { return std::isspace(c); }), media.end());
  std::transform(media.begin(), media.end(), media.begin(), [](unsigned char c) { return std::tolower(c); });
  return media;
}

// application/json everywhere; a PATCH is an RFC 7396 merge patch, so it also
// takes that RFC's own media type.
constexpr std::string_view kMergePatchJson = "application/merge-patch+json";

bool IsAcceptedContentType(const std::string& content_type, bool is_patch) {
  const std::string media = MediaType(content_type);
  return media == "application/json" || (is_patch && media == kMergePatchJson);
}

}  // namespace

void ReplyJson(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

void ReplyError(httplib::Response& res, const ApiError& error) {
  if (error.status >= 500) {
    spdlog::error("http {} {}: {}", error.status, error.code, error.message);
  } else {
    spdlog::debug("http {} {}: {}", error.status, error.code, error.message);
  }
  ReplyJson(res, error.status, error.ToJson());
}

void Reply(httplib::Response& res, const Result<Ok>& result) {
  if (const auto* error = std::get_if<ApiError>(&result)) {
    ReplyError(res, *error);
  } else {
    ReplyJson(res, 200, {{"accepted", true}});
  }
}

void Reply(httplib::Response& res, const Result<MotionReply>& result) {
  if (const auto* error = std::get_if<ApiError>(&result)) {
    ReplyError(res, *error);
  } else {
    ReplyJson(res, 200, std::get<MotionReply>(result).ToJson());
  }
}

Router::Router(httplib::Server& server, RouterOptions options) : server_(server), options_(std::move(options)) {}

std::string_view Router::CurrentRoute() { return t_current_route; }
void Router::ClearCurrentRoute() { t_current_route = {}; }

void Router::Add(const std::string& method, const std::string& pattern, bool fallback) {
  entries_.push_back(Entry{method, pattern, std::regex(pattern), fallback});
}

void Router::Get(const std::string& pattern, RouteHandler handler, Access access) {
  Add("GET", pattern, false);
  server_.Get(pattern, Wrap("GET", entries_.back().pattern, BodyRule::kNone, access, std::move(handler)));
}

void Router::Post(const std::string& pattern, BodyRule body, RouteHandler handler) {
  Add("POST", pattern, false);
  server_.Post(pattern, Wrap("POST", entries_.back().pattern, body, Access::kDefault, std::move(handler)));
}

void Router::Patch(const std::string& pattern, BodyRule body, RouteHandler handler) {
  Add("PATCH", pattern, false);
  server_.Patch(pattern, Wrap("PATCH", entries_.back().pattern, body, Access::kDefault, std::move(handler)));
}

void Router::Delete(const std::string& pattern, RouteHandler handler) {
  Add("DELETE", pattern, false);
  server_.Delete(pattern, Wrap("DELETE", entries_.back().pattern, BodyRule::kNone, Access::kDefault, std::move(handler)));
}

void Router::Fallback(const std::string& pattern, RouteHandler handler) {
  Add("GET", pattern, true);
  // The label is the fixed word "static" so file names never become metric labels.
  static const std::string kStaticLabel = "static";
  server_.Get(pattern, Wrap("GET", kStaticLabel, BodyRule::kNone, Access::kOpen, std::move(handler)));
}

std::vector<std::string> Router::AllowedMethods(const std::string& path) const {
  std::vector<std::string> methods;
  for (const Entry& e : entries_) {
    if (e.fallback || !std::regex_match(path, e.regex)) continue;
    if (std::find(methods.begin(), methods.end(), e.method) == methods.end()) methods.push_back(e.method);
  }
  return methods;
}

std::optional<std::string_view> Router::MatchRoute(const std::string& method, const std::string& path) const {
  const std::string m = method == "HEAD" ? "GET" : method;
  for (const Entry& e : entries_) {
    if (e.method == m && std::regex_match(path, e.regex)) return e.fallback ? std::string_view("static") : std::string_view(e.pattern);
  }
  return std::nullopt;
}

std::vector<std::pair<std::string, std::string>> Router::Routes() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Entry& e : entries_) {
    if (!e.fallback) out.emplace_back(e.method, e.pattern);
  }
  return out;
}

httplib::Server::Handler Router::Wrap(const std::string& method, const std::string& pattern, BodyRule body, Access access,
                                      RouteHandler handler) {
  const bool is_read = method == "GET";
  const bool is_patch = method == "PATCH";
  return [this, &pattern, body, access, is_read, is_patch, handler = std::move(handler)](const httplib::Request& req, httplib::Response& res) {
    t_current_route = pattern;
    if (options_.edge != nullptr) {
      // Host first (DNS rebinding), then Origin on anything that changes state
      // (cross-site requests), before the token and before any body is parsed.
      const auto header = [&req](const char* name) -> std::optional<std::string_view> {
        if (!req.has_header(name)) return std::nullopt;
        const auto it = req.headers.find(name);
        return std::string_view(it->second);
      };
      if (auto refused = options_.edge->CheckHost(header("Host"))) return ReplyError(res, *refused);
      if (!is_read) {
        if (auto refused = options_.edge->CheckOrigin(header("Origin"))) return ReplyError(res, *refused);
      }
    }
    const bool needs_token = access == Access::kDefault && options_.token && (!is_read || options_.protect_reads);
    if (needs_token) {
      const std::string authorization = req.get_header_value("Authorization");  // by value: keep it alive
      const auto token = BearerToken(authorization);
      if (!token || !TokenMatches(*options_.token, *token)) {
        res.set_header("WWW-Authenticate", "Bearer");
        ReplyError(res, MakeError(401, "unauthorized",
                                  token ? "The bearer token is wrong." : "This request needs the header \"Authorization: Bearer TOKEN\"."));
        return;
      }
    }
    if (body != BodyRule::kNone && !req.body.empty() && !IsAcceptedContentType(req.get_header_value("Content-Type"), is_patch)) {
      // fmt, not "\"" + std::string: GCC 12's -O3 -Wrestrict misfires on the latter.
      const std::string got = req.has_header("Content-Type") ? fmt::format("\"{}\"", req.get_header_value("Content-Type")) : "none";
      const std::string want = is_patch ? fmt::format("application/json or {}", kMergePatchJson) : "application/json";
      ReplyError(res, MakeError(415, "unsupported_media_type", "The body must be sent with Content-Type: " + want + " (got " + got + ")."));
      return;
    }
    try {
      const json parsed = body == BodyRule::kNone ? json(nullptr) : ParseBody(req.body);
      handler(HttpRequest{req, parsed}, res);
    } catch (const RequestError& e) {
      ReplyError(res, e.error());
    }
  };
}

}  // namespace mecanumd::server
