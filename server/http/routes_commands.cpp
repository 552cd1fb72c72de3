// Motion and safety: POST /api/v1/cmd/{twist,wheels,stop}, POST/DELETE
// /api/v1/estop, POST /api/v1/faults/clear, POST /api/v1/odometry/reset.
// All go through CommandService, the same path as the WebSocket.

#include "server/http/routes.hpp"
#include "server/request_json.hpp"

namespace mecanumd::server {

void RegisterCommandRoutes(Router& router, const RouteContext& ctx) {
  router.Post("/api/v1/cmd/twist", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    Reply(res, ctx.commands.Twist(req.body, kRestSource));
  });
  router.Post("/api/v1/cmd/wheels", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    Reply(res, ctx.commands.Wheels(req.body, kRestSource));
  });
  router.Post("/api/v1/cmd/stop", BodyRule::kOptional, [&ctx](const HttpRequest& req, httplib::Response& res) {
    RequireNoFields(req.body);
    Reply(res, ctx.commands.Stop(kRestSource));
  });
  router.Post("/api/v1/estop", BodyRule::kOptional, [&ctx](const HttpRequest& req, httplib::Response& res) {
    RequireNoFields(req.body);
    Reply(res, ctx.commands.EStop(kRestSource));
  });
  // No body, or an empty JSON object: a clear never takes options, and a
  // field sent here must not be dropped unread (400, whatever its media type:
  // the operation documents no request body).
  router.Delete("/api/v1/estop", BodyRule::kNone, [&ctx](const HttpRequest& req, httplib::Response& res) {
    if (!req.raw.body.empty()) RequireNoFields(ParseBody(req.raw.body));
    Reply(res, ctx.commands.EStopClear(kRestSource));
  });
  router.Post("/api/v1/faults/clear", BodyRule::kOptional, [&ctx](const HttpRequest& req, httplib::Response& res) {
    RequireNoFields(req.body);
    const Result<FaultClearReply> r = ctx.commands.FaultsClear(kRestSource);
    if (const auto* error = std::get_if<ApiError>(&r)) return ReplyError(res, *error);
    // 202 while the drive is still resetting: GET /api/v1/state shows fault_reset_pending until it is done.
    if (std::get<FaultClearReply>(r).reset_pending) {
      return ReplyJson(res, 202, {{"accepted", true}, {"reset_pending", true}});
    }
    ReplyJson(res, 200, {{"accepted", true}});
  });
  router.Post("/api/v1/odometry/reset", BodyRule::kOptional, [&ctx](const HttpRequest& req, httplib::Response& res) {
    Reply(res, ctx.commands.OdometryReset(req.body, kRestSource));
  });
}

}  // namespace mecanumd::server
