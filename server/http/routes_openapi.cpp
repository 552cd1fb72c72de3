// GET /api/v1/openapi.json: server/openapi.json, embedded at build time.

#include "server/http/routes.hpp"

namespace mecanumd::server {

extern const char* const kOpenApiJson;  // generated from server/openapi.json

void RegisterOpenApiRoutes(Router& router, const RouteContext&) {
  router.Get("/api/v1/openapi.json", [](const HttpRequest&, httplib::Response& res) {
    res.status = 200;
    res.set_content(kOpenApiJson, "application/json");
  });
}

}  // namespace mecanumd::server
