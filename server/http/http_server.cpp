#include "server/http/http_server.hpp"

#include "server/http/http_front.hpp"
#include "server/http/routes.hpp"
#include "server/request_json.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <stdexcept>

namespace mecanumd::server {

using namespace std::chrono_literals;

namespace {

// The HTTP edge's limits (docs/api.md, "Limits"). The accept front
// (http_front.hpp) enforces them before a worker sees a request; httplib's
// own settings below repeat them as defence in depth.
constexpr std::chrono::seconds kRequestTimeout = 5s;  // a whole request; also the keep-alive idle time
constexpr std::chrono::seconds kWriteTimeout = 5s;
constexpr time_t kKeepAliveTimeout_s = 5;
constexpr std::size_t kMaxHeaderLineBytes = 8 * 1024;
constexpr std::size_t kMaxHeadBytes = 16 * 1024;
constexpr std::size_t kMaxConnections = 256;
constexpr std::size_t kMaxRequestsPerConnection = 100;
// Workers only run handlers (the front does all network waiting), so a few suffice.
constexpr std::size_t kWorkerThreads = 4;

thread_local std::optional<std::chrono::steady_clock::time_point> t_request_start;

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

struct HttpServer::Impl {
  Impl(HttpServerOptions options_in, ControlLoop& loop_in, CommandService& commands_in, ConfigStore& config_in)
      : options(std::move(options_in)),
        loop(loop_in),
        commands(commands_in),
        config(config_in),
        ws_port(options.ws_port),
        router(server, RouterOptions{options.token, options.protect_reads, options.edge}),
        ctx{loop, commands, config, options, metrics, ws_port},
        front(FrontOptions(options), server, metrics.edge()) {}

  static HttpFrontOptions FrontOptions(const HttpServerOptions& o) {
    HttpFrontOptions f;
    f.bind = o.bind;
    f.port = o.port;
    f.limits = HeadLimits{kMaxHeaderLineBytes, kMaxHeadBytes, kMaxBodyBytes};
    f.request_timeout = kRequestTimeout;
    f.write_timeout = kWriteTimeout;
    f.max_connections = kMaxConnections;
    f.max_requests_per_connection = kMaxRequestsPerConnection;
    f.workers = kWorkerThreads;
    return f;
  }

  void Setup();
  httplib::Server::HandlerResponse OnError(const httplib::Request& req, httplib::Response& res);
  void OnException(const httplib::Request& req, httplib::Response& res, const std::exception_ptr& ep);
  void OnLog(const httplib::Request& req, const httplib::Response& res);

  HttpServerOptions options;
  ControlLoop& loop;
  CommandService& commands;
  ConfigStore& config;
  std::atomic<int> ws_port;
  HttpMetrics metrics;
  ProcessingServer server;
  Router router;
  RouteContext ctx;
  HttpFront front;  // owns the sockets; `server` only processes requests
  int port{-1};
};

void HttpServer::Impl::Setup() {
  // The sockets (bind, TCP_NODELAY, SO_REUSEADDR without SO_REUSEPORT,
  // timeouts) belong to the front; these keep httplib's own checks and make
  // its Keep-Alive header tell the front's real numbers.
  server.set_payload_max_length(kMaxBodyBytes);
  server.set_read_timeout(kRequestTimeout);
  server.set_write_timeout(kWriteTimeout);
  server.set_keep_alive_timeout(kKeepAliveTimeout_s);
  server.set_keep_alive_max_count(kMaxRequestsPerConnection);

  server.set_pre_routing_handler([](const httplib::Request& req, httplib::Response&) {
    t_request_start = std::chrono::steady_clock::now();
    // HTTP/1.1 (RFC 9112 6.3): a request with neither Content-Length nor
    // Transfer-Encoding has no body. cpp-httplib 0.11.4 instead reads a POST
    // or PATCH body until the peer closes, so `curl -X POST URL` would hang
    // for the read timeout and get a 400. Say "no body" explicitly. The
    // Request object httplib passes here is its own non-const one.
    if ((req.method == "POST" || req.method == "PATCH" || req.method == "PUT") && !req.has_header("Content-Length") &&
        !req.has_header("Transfer-Encoding")) {
      const_cast<httplib::Request&>(req).headers.emplace("Content-Length", "0");
    }
    Router::ClearCurrentRoute();
    return httplib::Server::HandlerResponse::Unhandled;
  });
  server.set_error_handler(httplib::Server::HandlerWithResponse(
      [this](const httplib::Request& req, httplib::Response& res) { return OnError(req, res); }));
  server.set_exception_handler(
      [this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) { OnException(req, res, ep); });
  server.set_logger([this](const httplib::Request& req, const httplib::Response& res) { OnLog(req, res); });

  RegisterStateRoutes(router, ctx);
  RegisterCommandRoutes(router, ctx);
  RegisterMotionRoutes(router, ctx);
  RegisterConfigRoutes(router, ctx);
  RegisterKinematicsRoutes(router, ctx);
  RegisterMetricsRoutes(router, ctx);
  RegisterOpenApiRoutes(router, ctx);
  RegisterStaticFiles(router, ctx);
}

// httplib calls this for every status >= 400. Replies our routes wrote already
// carry a JSON body; the rest (no route, body too large, bad request line) get
// the one error shape here.
httplib::Server::HandlerResponse HttpServer::Impl::OnError(const httplib::Request& req, httplib::Response& res) {
  if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
  ApiError error;
  switch (res.status) {
    case 404: {
      const auto allowed = router.AllowedMethods(req.path);
      if (!allowed.empty()) {
        std::vector<std::string> with_head = allowed;
        if (std::find(allowed.begin(), allowed.end(), "GET") != allowed.end()) with_head.push_back("HEAD");
        res.set_header("Allow", Join(with_head));
        error = MakeError(405, "method_not_allowed", req.method + " is not allowed on " + req.path + "; use " + Join(allowed) + ".");
      } else {
        error = MakeError(404, "not_found", "No endpoint at " + req.path + "; GET /api/v1/openapi.json lists them all.");
      }
      break;
    }
    case 413:
      error = MakeError(413, "payload_too_large", "The body is larger than the limit of " + std::to_string(kMaxBodyBytes) + " bytes.");
      break;
    case 414:
      error = MakeError(414, "uri_too_long", "The request URI is too long.");
      break;
    case 400:
      error = MakeError(400, "bad_request", "The request is malformed (request line, method or headers).");
      break;
    case 500:
      error = MakeError(500, "internal_error", "The server failed to handle the request; see its log.");
      break;
    default:
      error = MakeError(res.status, "http_error", "The request failed with HTTP status " + std::to_string(res.status) + ".");
      break;
  }
  ReplyError(res, error);
  return httplib::Server::HandlerResponse::Handled;
}

void HttpServer::Impl::OnException(const httplib::Request& req, httplib::Response& res, const std::exception_ptr& ep) {
  std::string what = "unknown exception";
  try {
    if (ep) std::rethrow_exception(ep);
  } catch (const std::exception& e) {
    what = e.what();
  } catch (...) {
  }
  spdlog::error("http {} {}: unhandled exception: {}", req.method, req.path, what);
  ReplyJson(res, 500, MakeError(500, "internal_error", "The server failed to handle the request; see its log.").ToJson());
}

void HttpServer::Impl::OnLog(const httplib::Request& req, const httplib::Response& res) {
  std::string_view route = Router::CurrentRoute();
  if (route.empty()) {
    // Errors raised before a route ran (413, 404/405): count them under the
    // pattern the path matches, or "unmatched", never the raw path.
    route = router.MatchRoute(req.method, req.path).value_or("unmatched");
  }
  metrics.Count(route, req.method, res.status);
  if (spdlog::should_log(spdlog::level::debug)) {
    double ms = 0.0;
    if (t_request_start) ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - *t_request_start).count();
    spdlog::debug("http {} {} {} {:.3f} ms ({})", req.method, req.path, res.status, ms, route);
  }
  t_request_start.reset();
  Router::ClearCurrentRoute();
}

HttpServer::HttpServer(HttpServerOptions options, ControlLoop& loop, CommandService& commands, ConfigStore& config)
    : impl_(std::make_unique<Impl>(std::move(options), loop, commands, config)) {
  impl_->Setup();
}

HttpServer::~HttpServer() { Stop(); }

void HttpServer::Bind() {
  const auto& o = impl_->options;
  impl_->port = impl_->front.Bind() ? impl_->front.port() : -1;
  if (impl_->port < 0) {
    throw std::runtime_error("cannot listen for HTTP on " + o.bind + ":" + std::to_string(o.port) +
                             " (is the port in use, or the address not local?)");
  }
}

int HttpServer::port() const { return impl_->port; }

void HttpServer::Run() { impl_->front.Run(); }

void HttpServer::Stop() { impl_->front.Stop(); }

void HttpServer::SetWsPort(int ws_port) { impl_->ws_port = ws_port; }

}  // namespace mecanumd::server
