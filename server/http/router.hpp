#pragma once
// The one wrapper every REST route goes through: token check, Content-Type
// check, strict body parsing, error replies, and the route label that the
// access log and /metrics count by. Route files (routes_*.cpp) register thin
// lambdas here; nothing else touches httplib's handler tables.

#include "server/api_error.hpp"
#include "server/command_service.hpp"
#include "server/edge/edge_policy.hpp"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <deque>
#include <functional>
#include <optional>
#include <regex>
#include <string>
#include <string_view>
#include <vector>

namespace mecanumd::server {

/// What a route accepts as a body.
enum class BodyRule {
  kNone,      ///< GET, DELETE: any body is ignored
  kOptional,  ///< may be empty (no Content-Type needed) or a JSON object
  kRequired,  ///< must be a JSON object with Content-Type: application/json (a PATCH also application/merge-patch+json)
};

/// Who may call a route when a token is configured.
enum class Access {
  kDefault,  ///< writes need the token; reads need it only with protect_reads
  kOpen,     ///< never needs the token (health probes, the dashboard's files)
};

/// What a handler gets: the raw request and its parsed body (null when empty).
struct HttpRequest {
  const httplib::Request& raw;
  const nlohmann::json& body;
};

using RouteHandler = std::function<void(const HttpRequest&, httplib::Response&)>;

struct RouterOptions {
  std::optional<std::string> token;  ///< bearer token for writes (and reads with protect_reads)
  bool protect_reads{false};
  /// Host check on every route, Origin check on every mutating one; null: none (unit tests).
  const EdgePolicy* edge{nullptr};
};

class Router {
 public:
  Router(httplib::Server& server, RouterOptions options);

  void Get(const std::string& pattern, RouteHandler handler, Access access = Access::kDefault);
  void Post(const std::string& pattern, BodyRule body, RouteHandler handler);
  void Patch(const std::string& pattern, BodyRule body, RouteHandler handler);
  void Delete(const std::string& pattern, RouteHandler handler);
  /// A GET catch-all registered last (the static files); it never makes a
  /// path "known", so POST /anything is 404, not 405.
  void Fallback(const std::string& pattern, RouteHandler handler);

  /// Methods registered for `path` ("GET", "POST", ...), for 405 and Allow.
  [[nodiscard]] std::vector<std::string> AllowedMethods(const std::string& path) const;
  /// The route pattern `method path` matches, if any (for counting errors by
  /// route); the view stays valid as long as the Router.
  [[nodiscard]] std::optional<std::string_view> MatchRoute(const std::string& method, const std::string& path) const;
  /// Every registered (method, pattern), in registration order.
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> Routes() const;

  /// The route label of the request being handled on this thread ("" if no
  /// route matched). Set by the wrapper; cleared by ClearCurrentRoute.
  [[nodiscard]] static std::string_view CurrentRoute();
  static void ClearCurrentRoute();

 private:
  struct Entry {
    std::string method;
    std::string pattern;
    std::regex regex;
    bool fallback{false};
  };
  httplib::Server::Handler Wrap(const std::string& method, const std::string& pattern, BodyRule body, Access access,
                                RouteHandler handler);
  void Add(const std::string& method, const std::string& pattern, bool fallback);

  httplib::Server& server_;
  RouterOptions options_;
  std::deque<Entry> entries_;  // deque: the patterns' addresses stay stable for CurrentRoute
};

/// Writes a JSON body with `status`.
void ReplyJson(httplib::Response& res, int status, const nlohmann::json& body);
/// Writes the one error shape and logs it once (debug for 4xx, error for 5xx).
void ReplyError(httplib::Response& res, const ApiError& error);
/// {"accepted":true} or the error.
void Reply(httplib::Response& res, const Result<Ok>& result);
/// MotionReply JSON or the error.
void Reply(httplib::Response& res, const Result<MotionReply>& result);

}  // namespace mecanumd::server
