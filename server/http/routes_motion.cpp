// Planned motion: POST /api/v1/cmd/goto, POST /api/v1/cmd/path,
// POST /api/v1/motion/plan (the plan without moving), GET /api/v1/motion.
// All go through CommandService::motion(), the same path as the WebSocket.

#include "server/http/routes.hpp"

namespace mecanumd::server {

namespace {
void ReplyResult(httplib::Response& res, const std::variant<nlohmann::json, ApiError>& result) {
  if (const ApiError* e = std::get_if<ApiError>(&result)) return ReplyError(res, *e);
  ReplyJson(res, 200, std::get<nlohmann::json>(result));
}
}  // namespace

void RegisterMotionRoutes(Router& router, const RouteContext& ctx) {
  router.Post("/api/v1/cmd/goto", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    ReplyResult(res, ctx.commands.motion().Goto(req.body, kRestSource));
  });
  router.Post("/api/v1/cmd/path", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    ReplyResult(res, ctx.commands.motion().Path(req.body, kRestSource));
  });
  router.Post("/api/v1/motion/plan", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    ReplyResult(res, ctx.commands.motion().Preview(req.body));
  });
  router.Get("/api/v1/motion", [&ctx](const HttpRequest&, httplib::Response& res) {
    ReplyJson(res, 200, ctx.commands.motion().State());
  });
}

}  // namespace mecanumd::server
