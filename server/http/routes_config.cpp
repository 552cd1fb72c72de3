// GET /api/v1/config (the effective config) and PATCH /api/v1/config (live limits).

#include "core/config/config_json.hpp"
#include "server/http/routes.hpp"
#include "server/request_json.hpp"

namespace mecanumd::server {

void RegisterConfigRoutes(Router& router, const RouteContext& ctx) {
  router.Get("/api/v1/config", [&ctx](const HttpRequest&, httplib::Response& res) { ReplyJson(res, 200, ctx.config.ConfigJson()); });
  router.Patch("/api/v1/config", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    RequireObject(req.body);
    auto result = ctx.config.Patch(req.body, ctx.loop);
    if (const auto* error = std::get_if<ApiError>(&result)) {
      ReplyError(res, *error);
    } else {
      ReplyJson(res, 200, std::get<nlohmann::json>(result));
    }
  });
}

}  // namespace mecanumd::server
