// GET /healthz, /readyz, /api/v1/info, /api/v1/state.

#include "core/loop/control_loop.hpp"
#include "server/http/routes.hpp"
#include "server/telemetry_json.hpp"

#include <memory>
#include <mutex>

namespace mecanumd::server {

using nlohmann::json;

namespace {

// The host part of a Host header ("example:8080" -> "example", "[::1]:8080" -> "[::1]").
std::string HostPart(const std::string& host_header) {
  if (host_header.empty()) return {};
  if (host_header.front() == '[') return host_header.substr(0, host_header.find(']') + 1);
  return host_header.substr(0, host_header.find(':'));
}

std::string UrlHost(const std::string& address) {
  if (address.find(':') != std::string::npos) return "[" + address + "]";  // IPv6 literal
  if (address == "0.0.0.0") return "127.0.0.1";
  return address;
}

// The state JSON of the newest telemetry, serialised once per loop cycle
// however many clients poll: the snapshot's seq says whether it changed (same
// seq, same telemetry, same names), so a hit costs one telemetry read and a
// string copy instead of building the JSON again.
class StateCache {
 public:
  std::shared_ptr<const std::string> Get(const RouteContext& ctx) {
    const Telemetry t = ctx.loop.ReadTelemetry();
    {
      std::lock_guard lock(mutex_);
      if (body_ && seq_ == t.seq) return body_;
    }
    auto body = std::make_shared<const std::string>(
        TelemetryToJson(t, *ctx.config.kinematics(), ctx.loop.backend_kind()).dump(-1, ' ', false, json::error_handler_t::replace));
    std::lock_guard lock(mutex_);
    if (!body_ || t.seq >= seq_) {
      seq_ = t.seq;
      body_ = body;
    }
    return body;
  }

 private:
  std::mutex mutex_;
  std::uint64_t seq_{0};
  std::shared_ptr<const std::string> body_;
};

}  // namespace

void RegisterStateRoutes(Router& router, const RouteContext& ctx) {
  router.Get("/healthz", [](const HttpRequest&, httplib::Response& res) { ReplyJson(res, 200, {{"status", "ok"}}); }, Access::kOpen);

  router.Get(
      "/readyz",
      [&ctx](const HttpRequest&, httplib::Response& res) {
        const Telemetry t = ctx.loop.ReadTelemetry();
        std::string reason;
        if (!ctx.loop.running()) reason = "the control loop is not running";
        else if (t.mode == Mode::kFault) reason = "the drive reports a fault";
        else if (!t.backend_ok) reason = "the drive is not healthy";
        if (reason.empty()) {
          ReplyJson(res, 200, {{"ready", true}});
        } else {
          ReplyJson(res, 503, {{"ready", false}, {"reason", reason}});
        }
      },
      Access::kOpen);

  router.Get("/api/v1/info", [&ctx](const HttpRequest& req, httplib::Response& res) {
    std::string host = HostPart(req.raw.get_header_value("Host"));
    if (host.empty()) host = UrlHost(ctx.options.bind);
    ReplyJson(res, 200,
              {{"name", "mecanumd"},
               {"version", MECANUMD_VERSION},
               {"api", "v1"},
               {"backend", std::string(ctx.loop.backend_kind())},
               {"websocket_url", "ws://" + host + ":" + std::to_string(ctx.ws_port.load()) + "/api/v1/ws"}});
  });

  // The VDA 5050 adapter: connection, topics, operating mode and the last
  // state message it published (docs/fleet.md).
  router.Get("/api/v1/fleet", [&ctx](const HttpRequest&, httplib::Response& res) {
    ReplyJson(res, 200, ctx.options.fleet_status ? ctx.options.fleet_status() : json{{"enabled", false}});
  });

  auto cache = std::make_shared<StateCache>();
  router.Get("/api/v1/state", [&ctx, cache](const HttpRequest&, httplib::Response& res) {
    res.status = 200;
    res.set_content(*cache->Get(ctx), "application/json");
  });
}

}  // namespace mecanumd::server
