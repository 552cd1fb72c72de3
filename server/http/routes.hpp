#pragma once
// What every route file gets, and the one registration function per file.

#include "server/command_service.hpp"
#include "server/config_store.hpp"
#include "server/http/http_metrics.hpp"
#include "server/http/http_server.hpp"
#include "server/http/router.hpp"

#include <atomic>

namespace mecanumd {
class ControlLoop;
}

namespace mecanumd::server {

/// REST requests are anonymous commanders (SourceId 0).
inline constexpr SourceId kRestSource = 0;

struct RouteContext {
  ControlLoop& loop;
  CommandService& commands;
  ConfigStore& config;
  const HttpServerOptions& options;
  const HttpMetrics& metrics;
  const std::atomic<int>& ws_port;
};

void RegisterStateRoutes(Router& router, const RouteContext& ctx);       // healthz, readyz, info, state
void RegisterCommandRoutes(Router& router, const RouteContext& ctx);     // cmd/*, estop, faults, odometry
void RegisterMotionRoutes(Router& router, const RouteContext& ctx);      // cmd/goto, cmd/path, motion, motion/plan
void RegisterConfigRoutes(Router& router, const RouteContext& ctx);      // config
void RegisterKinematicsRoutes(Router& router, const RouteContext& ctx);  // kinematics, limits
void RegisterMetricsRoutes(Router& router, const RouteContext& ctx);     // /metrics
void RegisterOpenApiRoutes(Router& router, const RouteContext& ctx);     // openapi.json
/// Registered last: GET of any path outside /api/ reads a file under web_root.
void RegisterStaticFiles(Router& router, const RouteContext& ctx);

}  // namespace mecanumd::server
