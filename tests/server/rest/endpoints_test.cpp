// Every endpoint's happy path against the real binary.

#include "tests/server/rest/shared_server.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

class Endpoints : public ::testing::Test {
 protected:
  httplib::Client client_ = SharedServer().Client();
};

TEST_F(Endpoints, HealthzSaysOk) {
  const auto r = Get(client_, "/healthz");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, json({{"status", "ok"}}));
}

TEST_F(Endpoints, ReadyzIsReadyOnTheSimulatedDrive) {
  const auto r = Get(client_, "/readyz");
  EXPECT_EQ(r.status, 200) << r.raw;
  EXPECT_EQ(r.body, json({{"ready", true}}));
}

TEST_F(Endpoints, InfoNamesBackendAndWebSocketUrlFromHostHeader) {
  const auto r = Get(client_, "/api/v1/info", {{"Host", "localhost:8080"}});
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body["name"], "mecanumd");
  EXPECT_EQ(r.body["api"], "v1");
  EXPECT_EQ(r.body["backend"], "sim");
  EXPECT_FALSE(r.body["version"].get<std::string>().empty());
  EXPECT_EQ(r.body["websocket_url"], "ws://localhost:" + std::to_string(SharedServer().ws_port()) + "/api/v1/ws");
}

TEST_F(Endpoints, StateHasTheTelemetrySchema) {
  const auto r = Get(client_, "/api/v1/state");
  ASSERT_EQ(r.status, 200);
  for (const char* key : {"seq", "time_s", "mode", "reason", "estop", "command", "twist", "saturation", "wheels", "measured_twist", "pose", "loop", "backend"}) {
    EXPECT_TRUE(r.body.contains(key)) << key;
  }
  EXPECT_EQ(r.body["wheels"].size(), 4u);
  EXPECT_EQ(r.body["wheels"][0]["name"], "front_left");
  EXPECT_EQ(r.body["backend"]["kind"], "sim");
  EXPECT_GT(r.body["loop"]["cycles"].get<std::uint64_t>(), 0u);
}

TEST_F(Endpoints, KinematicsGivesHFRankAndWheels) {
  const auto r = Get(client_, "/api/v1/kinematics");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body["twist_order"], json({"wz", "vx", "vy"}));
  ASSERT_EQ(r.body["H"].size(), 4u);
  ASSERT_EQ(r.body["F"].size(), 3u);
  EXPECT_EQ(r.body["F"][0].size(), 4u);
  EXPECT_EQ(r.body["rank"], 3);
  // Paper eq. 27 with l = 0.25, w = 0.20, r = 0.05: row 1 = (-l-w, 1, -1) / r.
  EXPECT_NEAR(r.body["H"][0][0].get<double>(), -9.0, 1e-9);
  EXPECT_NEAR(r.body["H"][0][1].get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(r.body["H"][0][2].get<double>(), -20.0, 1e-9);
  const json& w = r.body["wheels"][1];
  EXPECT_EQ(w["name"], "front_right");
  EXPECT_NEAR(w["gamma_deg"].get<double>(), 45.0, 1e-9);
  EXPECT_EQ(w["limit_rad_s"], 30.0);
  for (const char* key : {"x_m", "y_m", "beta_deg", "radius_m"}) EXPECT_TRUE(w.contains(key)) << key;
}

TEST_F(Endpoints, InverseScalesUniformlyAndNamesTheLimitingWheel) {
  const auto r = SendJson(client_, "POST", "/api/v1/kinematics/inverse", {{"vx", 3.0}});
  ASSERT_EQ(r.status, 200) << r.raw;
  for (const auto& u : r.body["wheel_speeds_rad_s"]) EXPECT_NEAR(u.get<double>(), 60.0, 1e-9);
  const json& s = r.body["saturated"];
  EXPECT_NEAR(s["scale"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(s["twist"]["vx"].get<double>(), 1.5, 1e-12);
  EXPECT_TRUE(s["limiting_wheel"].is_string());
  for (const auto& u : s["wheel_speeds_rad_s"]) EXPECT_NEAR(u.get<double>(), 30.0, 1e-9);
}

TEST_F(Endpoints, InverseInWorldFrameUsesTheGivenHeading) {
  // World +x at heading pi/2 is body -y (strafe right).
  const auto world = SendJson(client_, "POST", "/api/v1/kinematics/inverse", {{"vx", 0.5}, {"frame", "world"}, {"theta", std::numbers::pi / 2}});
  const auto body = SendJson(client_, "POST", "/api/v1/kinematics/inverse", {{"vy", -0.5}});
  ASSERT_EQ(world.status, 200) << world.raw;
  ASSERT_EQ(body.status, 200);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(world.body["wheel_speeds_rad_s"][i].get<double>(), body.body["wheel_speeds_rad_s"][i].get<double>(), 1e-9);
  }
}

TEST_F(Endpoints, ForwardRecoversTheTwistAndReportsResidual) {
  const auto r = SendJson(client_, "POST", "/api/v1/kinematics/forward", {{"wheel_speeds_rad_s", {10, 10, 10, 10}}});
  ASSERT_EQ(r.status, 200) << r.raw;
  EXPECT_NEAR(r.body["twist"]["vx"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(r.body["twist"]["vy"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(r.body["twist"]["wz"].get<double>(), 0.0, 1e-12);
  for (const auto& e : r.body["residual_rad_s"]) EXPECT_NEAR(e.get<double>(), 0.0, 1e-9);
  const auto slip = SendJson(client_, "POST", "/api/v1/kinematics/forward", {{"wheel_speeds_rad_s", {10, 10, 10, 11}}});
  EXPECT_GT(std::abs(slip.body["residual_rad_s"][3].get<double>()), 0.1);
}

TEST_F(Endpoints, MaxTwistAlongDiagonalIsLimitedByTwoWheels) {
  const auto r = SendJson(client_, "POST", "/api/v1/limits/max-twist", {{"vx", 1.0}, {"vy", 1.0}});
  ASSERT_EQ(r.status, 200) << r.raw;
  // Diagonal: wheels 2 and 4 carry (vx + vy) / r = 30 at k = 0.75.
  EXPECT_NEAR(r.body["scale"].get<double>(), 0.75, 1e-9);
  EXPECT_NEAR(r.body["twist"]["vx"].get<double>(), 0.75, 1e-9);
  EXPECT_EQ(r.body["limiting_wheels"], json({"front_right", "rear_left"}));
}

TEST_F(Endpoints, RegionIsACounterClockwisePolygon) {
  const auto r = Get(client_, "/api/v1/limits/region?wz=1");
  ASSERT_EQ(r.status, 200) << r.raw;
  EXPECT_EQ(r.body["wz"], 1.0);
  const json& v = r.body["vertices"];
  ASSERT_GE(v.size(), 3u);
  double area2 = 0.0;  // shoelace: positive for counter-clockwise
  for (std::size_t i = 0; i < v.size(); ++i) {
    const json& a = v[i];
    const json& b = v[(i + 1) % v.size()];
    area2 += a["vx"].get<double>() * b["vy"].get<double>() - b["vx"].get<double>() * a["vy"].get<double>();
  }
  EXPECT_GT(area2, 0.0);
  const auto none = Get(client_, "/api/v1/limits/region?wz=100");
  ASSERT_EQ(none.status, 200);
  EXPECT_TRUE(none.body["vertices"].empty());
  EXPECT_EQ(Get(client_, "/api/v1/limits/region").body["wz"], 0.0);
}

TEST_F(Endpoints, ConfigGetReturnsTheEffectiveConfigWithBoundPorts) {
  const auto r = Get(client_, "/api/v1/config");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body["name"], "paper_mecanum");
  EXPECT_EQ(r.body["wheels"].size(), 4u);
  EXPECT_EQ(r.body["server"]["port"], SharedServer().port());
  EXPECT_EQ(r.body["server"]["ws_port"], SharedServer().ws_port());
  EXPECT_TRUE(r.body["server"]["token"].is_null());
}

TEST_F(Endpoints, ConfigPatchChangesLiveLimitsAndKinematicsFollow) {
  json wheels = json::array();
  for (int i = 0; i < 4; ++i) wheels.push_back({{"max_wheel_speed_rad_s", 20.0}, {"max_accel_rad_s2", 50.0}});
  const auto r = SendJson(client_, "PATCH", "/api/v1/config", {{"limits", {{"watchdog_s", 0.4}}}, {"wheels", wheels}});
  ASSERT_EQ(r.status, 200) << r.raw;
  EXPECT_EQ(r.body["limits"]["watchdog_s"], 0.4);
  EXPECT_EQ(r.body["wheels"][2]["max_wheel_speed_rad_s"], 20.0);
  EXPECT_EQ(Get(client_, "/api/v1/config").body["wheels"][2]["max_accel_rad_s2"], 50.0);
  EXPECT_EQ(Get(client_, "/api/v1/kinematics").body["wheels"][0]["limit_rad_s"], 20.0);
  const auto s = SendJson(client_, "POST", "/api/v1/limits/max-twist", {{"vx", 1.0}});
  EXPECT_NEAR(s.body["twist"]["vx"].get<double>(), 1.0, 1e-9);  // 20 rad/s * 0.05 m
  // The loop reports the new limit in its telemetry.
  const json st = WaitForState(client_, [](const json& s) { return s["wheels"][0]["limit_rad_s"] == 20.0; }, 1s);
  EXPECT_EQ(st["wheels"][0]["limit_rad_s"], 20.0);
  // Restore.
  for (auto& w : wheels) w = {{"max_wheel_speed_rad_s", 30.0}, {"max_accel_rad_s2", 60.0}};
  EXPECT_EQ(SendJson(client_, "PATCH", "/api/v1/config", {{"limits", {{"watchdog_s", 0.5}}}, {"wheels", wheels}}).status, 200);
}

TEST_F(Endpoints, ConfigPatchTakesTheMergePatchMediaType) {
  // RFC 7396's own media type, with or without parameters; the patch applies.
  const auto r = Send(client_, "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":0.45}})", "application/merge-patch+json");
  ASSERT_EQ(r.status, 200) << r.raw;
  EXPECT_EQ(r.body["limits"]["watchdog_s"], 0.45);
  const auto back = Send(client_, "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":0.5}})", "Application/Merge-Patch+JSON; charset=utf-8");
  ASSERT_EQ(back.status, 200) << back.raw;
  EXPECT_EQ(Get(client_, "/api/v1/config").body["limits"]["watchdog_s"], 0.5);
  // Other media types are still refused, and nothing changed.
  const auto text = Send(client_, "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":0.3}})", "text/plain");
  EXPECT_EQ(text.status, 415) << text.raw;
  EXPECT_EQ(text.body["error"]["code"], "unsupported_media_type");
  EXPECT_NE(text.body["error"]["message"].get<std::string>().find("application/merge-patch+json"), std::string::npos);
  // A merge patch is a PATCH thing: a command body in that type is 415.
  const auto twist = Send(client_, "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "application/merge-patch+json");
  EXPECT_EQ(twist.status, 415) << twist.raw;
  EXPECT_EQ(Get(client_, "/api/v1/config").body["limits"]["watchdog_s"], 0.5);
}

TEST_F(Endpoints, SafetyCommandsAreAccepted) {
  for (const char* path : {"/api/v1/cmd/stop", "/api/v1/faults/clear", "/api/v1/odometry/reset"}) {
    const auto r = Send(client_, "POST", path, "", "");
    EXPECT_EQ(r.status, 200) << path << " " << r.raw;
    EXPECT_EQ(r.body, json({{"accepted", true}})) << path;
  }
  EXPECT_EQ(SendJson(client_, "POST", "/api/v1/cmd/stop", json::object()).status, 200);
  EXPECT_EQ(Send(client_, "POST", "/api/v1/estop", "", "").status, 200);
  // The loop takes the command at its next cycle.
  EXPECT_EQ(WaitForState(client_, [](const json& s) { return s["estop"] == true; }, 1s)["estop"], true);
  EXPECT_EQ(Send(client_, "DELETE", "/api/v1/estop", "", "").status, 200);
  const json st = WaitForState(client_, [](const json& s) { return s["estop"] == false; }, 1s);
  EXPECT_EQ(st["estop"], false);
}

TEST_F(Endpoints, OdometryResetSetsThePose) {
  ASSERT_EQ(SendJson(client_, "POST", "/api/v1/odometry/reset", {{"x", 1.0}, {"y", -2.0}, {"theta", 0.5}}).status, 200);
  const json st = WaitForState(client_, [](const json& s) { return s["pose"]["x"] == 1.0; }, 1s);
  EXPECT_EQ(st["pose"], json({{"x", 1.0}, {"y", -2.0}, {"theta", 0.5}}));
  ASSERT_EQ(Send(client_, "POST", "/api/v1/odometry/reset", "", "").status, 200);
  EXPECT_EQ(WaitForState(client_, [](const json& s) { return s["pose"]["x"] == 0.0; }, 1s)["pose"]["x"], 0.0);
}

TEST_F(Endpoints, MetricsArePrometheusTextWithEveryFamily) {
  (void)Get(client_, "/api/v1/state");
  (void)Get(client_, "/api/v1/no/such/path/123");
  httplib::Result res = client_.Get("/metrics");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  const std::string& m = res->body;
  for (const char* needle :
       {"# TYPE mecanumd_loop_wakeup_latency_p99_seconds gauge", "mecanumd_loop_wakeup_latency_p99_seconds{window=\"1s\"}",
        "# TYPE mecanumd_loop_wakeup_latency_seconds histogram", "mecanumd_loop_wakeup_latency_seconds_bucket{le=\"+Inf\"}",
        "mecanumd_loop_wakeup_latency_seconds_bucket{le=\"5e-06\"}", "mecanumd_loop_wakeup_latency_seconds_sum ",
        "mecanumd_loop_overruns_total", "mecanumd_loop_cycles_total", "mecanumd_mode{mode=\"idle\"}", "mecanumd_mode{mode=\"estop\"}",
        "mecanumd_wheel_speed_radians_per_second{wheel=\"rear_left\",kind=\"measured\"}", "mecanumd_saturation_scale",
        "mecanumd_http_requests_total{route=\"/api/v1/state\",method=\"GET\",status=\"200\"}",
        "mecanumd_http_requests_total{route=\"unmatched\",method=\"GET\",status=\"404\"}", "mecanumd_websocket_clients"}) {
    EXPECT_NE(m.find(needle), std::string::npos) << needle;
  }
  // Raw paths never become labels.
  EXPECT_EQ(m.find("/no/such/path"), std::string::npos);
  // Histogram buckets are cumulative.
  std::uint64_t previous = 0;
  std::size_t pos = 0;
  const std::string bucket = "mecanumd_loop_wakeup_latency_seconds_bucket{";
  int buckets = 0;
  while ((pos = m.find(bucket, pos)) != std::string::npos) {
    const auto line_end = m.find('\n', pos);
    const std::uint64_t v = std::stoull(m.substr(m.rfind(' ', line_end) + 1, line_end));
    EXPECT_GE(v, previous);
    previous = v;
    ++buckets;
    pos = line_end;
  }
  EXPECT_EQ(buckets, 16);
}

TEST_F(Endpoints, OpenApiIsValidJsonListingEveryPath) {
  const auto r = Get(client_, "/api/v1/openapi.json");
  ASSERT_EQ(r.status, 200);
  ASSERT_TRUE(r.body.is_object()) << "not JSON";
  EXPECT_EQ(r.body["openapi"].get<std::string>().substr(0, 2), "3.");
  const std::vector<std::pair<std::string, std::string>> routes{
      {"/healthz", "get"}, {"/readyz", "get"}, {"/metrics", "get"}, {"/api/v1/info", "get"}, {"/api/v1/state", "get"},
      {"/api/v1/cmd/twist", "post"}, {"/api/v1/cmd/wheels", "post"}, {"/api/v1/cmd/stop", "post"}, {"/api/v1/estop", "post"},
      {"/api/v1/estop", "delete"}, {"/api/v1/faults/clear", "post"}, {"/api/v1/odometry/reset", "post"}, {"/api/v1/config", "get"},
      {"/api/v1/config", "patch"}, {"/api/v1/kinematics", "get"}, {"/api/v1/kinematics/inverse", "post"},
      {"/api/v1/kinematics/forward", "post"}, {"/api/v1/limits/max-twist", "post"}, {"/api/v1/limits/region", "get"},
      {"/api/v1/openapi.json", "get"}, {"/", "get"}, {"/api/v1/cmd/goto", "post"}, {"/api/v1/cmd/path", "post"},
      {"/api/v1/motion", "get"}, {"/api/v1/motion/plan", "post"}, {"/api/v1/fleet", "get"}};
  for (const auto& [path, method] : routes) {
    EXPECT_TRUE(r.body["paths"].contains(path) && r.body["paths"][path].contains(method)) << method << " " << path;
  }
  // And nothing documented that the server does not answer.
  EXPECT_EQ(r.body["paths"].size(), 24u);
}

TEST_F(Endpoints, RootServesTheDashboard) {
  httplib::Result res = client_.Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(res->body.find("<title>mecanumd dashboard"), std::string::npos);
  EXPECT_NE(res->body.find("type=\"module\""), std::string::npos);  // plain ES modules, no bundle
}

}  // namespace
}  // namespace mecanumd::server_test
