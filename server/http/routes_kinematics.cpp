// The pure kinematics of the current config (live speed limits included):
// GET /api/v1/kinematics, POST /api/v1/kinematics/{inverse,forward},
// POST /api/v1/limits/max-twist, GET /api/v1/limits/region?wz=W.

#include "core/kinematics/feasible_region.hpp"
#include "core/kinematics/saturation.hpp"
#include "server/http/routes.hpp"
#include "server/percent_decode.hpp"
#include "server/request_json.hpp"
#include "server/telemetry_json.hpp"

#include <Eigen/LU>

#include <charconv>
#include <string_view>
#include <utility>
#include <vector>
#include <cmath>
#include <numbers>

namespace mecanumd::server {

using nlohmann::json;

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

json Vector(const WheelVector& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

json WheelName(const ChassisKinematics& kinematics, std::optional<WheelIndex> wheel) {
  return wheel ? json(kinematics.wheel_name(*wheel)) : json(nullptr);
}

json Kinematics(const ChassisKinematics& kinematics) {
  json H = json::array();
  for (Eigen::Index r = 0; r < kinematics.H().rows(); ++r) H.push_back({kinematics.H()(r, 0), kinematics.H()(r, 1), kinematics.H()(r, 2)});
  json F = json::array();
  for (Eigen::Index r = 0; r < 3; ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < kinematics.F().cols(); ++c) row.push_back(kinematics.F()(r, c));
    F.push_back(row);
  }
  const Eigen::MatrixXd h = kinematics.H();
  json wheels = json::array();
  for (std::size_t i = 0; i < kinematics.wheel_count(); ++i) {
    const WheelSpec& w = kinematics.wheels()[i];
    wheels.push_back({{"name", w.name},
                      {"x_m", w.x_m},
                      {"y_m", w.y_m},
                      {"beta_deg", w.beta_rad * kDegPerRad},
                      {"gamma_deg", w.gamma_rad * kDegPerRad},
                      {"radius_m", w.radius_m},
                      {"limit_rad_s", kinematics.max_wheel_speed_rad_s()[static_cast<Eigen::Index>(i)]}});
  }
  return {{"twist_order", {"wz", "vx", "vy"}},
          {"H", H},
          {"F", F},
          {"rank", Eigen::FullPivLU<Eigen::MatrixXd>(h).rank()},
          {"wheels", wheels}};
}

json Inverse(const ChassisKinematics& kinematics, const json& body) {
  FieldReader reader(body);
  const TwistRequest t = ReadTwist(reader);
  // theta: the heading phi of H(phi); used only with frame "world".
  const double theta = reader.Number("theta", 0.0, kMaxPositionRequest_m);
  reader.Finish();
  const WheelVector u = t.world ? kinematics.InverseWorld(WorldTwist{t.wz, t.vx, t.vy}, theta)
                                : kinematics.Inverse(BodyTwist{t.wz, t.vx, t.vy});
  const SaturatedWheelSpeeds s = DesaturateWheelSpeeds(u, kinematics.max_wheel_speed_rad_s());
  return {{"wheel_speeds_rad_s", Vector(u)},
          {"saturated",
           {{"wheel_speeds_rad_s", Vector(s.wheel_speed_rad_s)},
            {"twist", {{"vx", t.vx * s.scale}, {"vy", t.vy * s.scale}, {"wz", t.wz * s.scale}}},
            {"frame", t.world ? "world" : "body"},
            {"scale", s.scale},
            {"limiting_wheel", WheelName(kinematics, s.limiting_wheel)}}}};
}

json Forward(const ChassisKinematics& kinematics, const json& body) {
  FieldReader reader(body);
  const WheelVector u = reader.Numbers("wheel_speeds_rad_s", kinematics.wheel_count(), kMaxWheelSpeedRequest_rad_s);
  reader.Finish();
  const ForwardResult f = kinematics.Forward(u);
  return {{"twist", TwistToJson(f.twist)}, {"residual_rad_s", Vector(f.residual)}};
}

json MaxTwist(const ChassisKinematics& kinematics, const json& body) {
  FieldReader reader(body);
  const double vx = reader.Number("vx", 0.0, kMaxLinearSpeedRequest_m_s);
  const double vy = reader.Number("vy", 0.0, kMaxLinearSpeedRequest_m_s);
  const double wz = reader.Number("wz", 0.0, kMaxYawRateRequest_rad_s);
  reader.Finish();
  if (vx == 0.0 && vy == 0.0 && wz == 0.0) {
    throw RequestError(MakeError(400, "zero_direction", "The direction (vx, vy, wz) must not be all zero."));
  }
  const MaxTwistResult r = MaxTwistAlong(kinematics, BodyTwist{wz, vx, vy});
  json names = json::array();
  for (WheelIndex i : r.limiting_wheels) names.push_back(kinematics.wheel_name(i));
  return {{"scale", r.scale}, {"twist", TwistToJson(r.twist)}, {"limiting_wheels", names}};
}

double ParseQueryNumber(const std::string& key, const std::string& text, double max_abs) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw RequestError(MakeError(400, "invalid_type", "Query parameter \"" + key + "\" must be a number, got \"" + text.substr(0, 40) + "\".", key));
  }
  if (!std::isfinite(value)) {
    throw RequestError(MakeError(400, "not_finite", "Query parameter \"" + key + "\" must be a finite number, got \"" + text.substr(0, 40) + "\".", key));
  }
  if (std::abs(value) > max_abs) {
    throw RequestError(MakeError(400, "out_of_range", "Query parameter \"" + key + "\" must be between -" + Quote(max_abs) + " and " + Quote(max_abs) + ", got " + text.substr(0, 40) + ".", key));
  }
  return value;
}

// One name or value of the query, percent-decoded.
std::string DecodeQueryPart(std::string_view part) {
  auto decoded = PercentDecode(part);
  if (!decoded) throw RequestError(MakeError(400, "invalid_query", "The query string has a '%' not followed by two hex digits."));
  return std::move(*decoded);
}

// The query of the raw request target, strictly: cpp-httplib's own parse
// keeps the last of repeated names and the last '='-separated piece of a
// value ("wz=1;vx=2" reads as wz=2), so what was sent could be lost silently.
std::vector<std::pair<std::string, std::string>> StrictQuery(const httplib::Request& req) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::string_view target(req.target);
  const std::size_t q = target.find('?');
  if (q == std::string_view::npos) return out;
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const std::size_t amp = rest.find('&');
    const std::string_view item = rest.substr(0, amp);
    rest = amp == std::string_view::npos ? std::string_view() : rest.substr(amp + 1);
    if (item.empty()) continue;  // "a=1&&b=2"
    const std::size_t eq = item.find('=');
    std::string key = DecodeQueryPart(item.substr(0, eq));
    std::string value = eq == std::string_view::npos ? std::string() : DecodeQueryPart(item.substr(eq + 1));
    for (const auto& [k, v] : out) {
      if (k == key) throw RequestError(MakeError(400, "duplicate_field", "Query parameter \"" + key + "\" is given more than once.", key));
    }
    out.emplace_back(std::move(key), std::move(value));
  }
  return out;
}

json Region(const ChassisKinematics& kinematics, const httplib::Request& req) {
  double wz = 0.0;
  for (const auto& [key, value] : StrictQuery(req)) {
    if (key != "wz") throw RequestError(MakeError(400, "unknown_field", "Query parameter \"" + key + "\" is not part of this request.", key));
    wz = ParseQueryNumber(key, value, kMaxYawRateRequest_rad_s);
  }
  json vertices = json::array();
  for (const PlanarVelocity& v : FeasibleRegion(kinematics, wz)) vertices.push_back({{"vx", v.vx_m_s}, {"vy", v.vy_m_s}});
  return {{"wz", wz}, {"vertices", vertices}};
}

}  // namespace

void RegisterKinematicsRoutes(Router& router, const RouteContext& ctx) {
  router.Get("/api/v1/kinematics", [&ctx](const HttpRequest&, httplib::Response& res) { ReplyJson(res, 200, Kinematics(*ctx.config.kinematics())); });
  router.Post("/api/v1/kinematics/inverse", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    ReplyJson(res, 200, Inverse(*ctx.config.kinematics(), req.body));
  });
  router.Post("/api/v1/kinematics/forward", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    ReplyJson(res, 200, Forward(*ctx.config.kinematics(), req.body));
  });
  router.Post("/api/v1/limits/max-twist", BodyRule::kRequired, [&ctx](const HttpRequest& req, httplib::Response& res) {
    ReplyJson(res, 200, MaxTwist(*ctx.config.kinematics(), req.body));
  });
  router.Get("/api/v1/limits/region", [&ctx](const HttpRequest& req, httplib::Response& res) {
    ReplyJson(res, 200, Region(*ctx.config.kinematics(), req.raw));
  });
}

}  // namespace mecanumd::server
