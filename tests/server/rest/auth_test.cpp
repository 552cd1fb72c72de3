// The token rules: with a token every write needs "Authorization: Bearer
// TOKEN"; reads stay open unless server.protect_reads; the compare is
// constant-time.

#include "server/http/router.hpp"
#include "tests/server/support/mecanumd_process.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* kToken = "s3cret-t0ken-for-tests";

httplib::Headers Bearer(const std::string& token) { return {{"Authorization", "Bearer " + token}}; }

class TokenFromEnv : public ::testing::Test {
 protected:
  MecanumdProcess server_{ProcessOptions().WithEnv("MECANUMD_TOKEN", kToken)};
  httplib::Client client_ = server_.Client();
};

TEST_F(TokenFromEnv, WritesWithoutTokenAre401AndChangeNothing) {
  const struct {
    std::string method, path, body;
  } writes[] = {{"POST", "/api/v1/cmd/twist", R"({"vx":0.3})"},
                {"POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1,1]})"},
                {"POST", "/api/v1/cmd/stop", ""},
                {"POST", "/api/v1/estop", ""},
                {"DELETE", "/api/v1/estop", ""},
                {"POST", "/api/v1/faults/clear", ""},
                {"POST", "/api/v1/odometry/reset", R"({"x":5})"},
                {"PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":2}})"},
                {"POST", "/api/v1/kinematics/inverse", R"({"vx":1})"}};
  const json config_before = Get(client_, "/api/v1/config").body;
  for (const auto& w : writes) {
    const auto r = Send(client_, w.method, w.path, w.body, w.body.empty() ? "" : "application/json");
    EXPECT_EQ(r.status, 401) << w.method << " " << w.path << " " << r.raw;
    EXPECT_EQ(r.body["error"]["code"], "unauthorized") << w.path;
  }
  std::this_thread::sleep_for(30ms);
  const json state = Get(client_, "/api/v1/state").body;
  EXPECT_EQ(state["mode"], "idle");
  EXPECT_EQ(state["estop"], false);
  EXPECT_EQ(state["pose"]["x"], 0.0);
  EXPECT_EQ(Get(client_, "/api/v1/config").body, config_before);
}

TEST_F(TokenFromEnv, WrongTokensAre401) {
  const std::string token = kToken;
  for (const httplib::Headers& h : {Bearer("wrong"), Bearer(token.substr(0, token.size() - 1)), Bearer(token + "x"), Bearer(""),
                                    httplib::Headers{{"Authorization", token}}, httplib::Headers{{"Authorization", "Basic " + token}},
                                    httplib::Headers{{"X-Token", token}}}) {
    const auto r = SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}, h);
    EXPECT_EQ(r.status, 401) << r.raw;
    EXPECT_EQ(r.body["error"]["code"], "unauthorized");
  }
  const auto r = SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}, Bearer("wrong"));
  EXPECT_EQ(r.headers.find("WWW-Authenticate")->second, "Bearer");
  EXPECT_EQ(Get(client_, "/api/v1/state").body["mode"], "idle");
}

TEST_F(TokenFromEnv, RightTokenIsAcceptedAndReadsStayOpen) {
  const auto r = SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}, Bearer(kToken));
  EXPECT_EQ(r.status, 200) << r.raw;
  // The scheme is case-insensitive (RFC 9110 11.1).
  EXPECT_EQ(SendJson(client_, "POST", "/api/v1/cmd/stop", json::object(), {{"Authorization", std::string("bearer ") + kToken}}).status, 200);
  for (const char* path : {"/api/v1/state", "/api/v1/config", "/api/v1/info", "/api/v1/kinematics", "/metrics", "/healthz", "/readyz", "/"}) {
    EXPECT_EQ(Get(client_, path).status, 200) << path;
  }
  // The effective config never shows the token.
  const json config = Get(client_, "/api/v1/config").body;
  EXPECT_EQ(config["server"]["token"], "***");
  EXPECT_EQ(config.dump().find(kToken), std::string::npos);
}

TEST(TokenFromConfig, ProtectReadsGuardsGetsButNotProbes) {
  json config = DefaultConfig();
  config["server"] = {{"token", kToken}, {"protect_reads", true}};
  MecanumdProcess server(ProcessOptions().WithConfig(config));
  httplib::Client client = server.Client();
  for (const char* path : {"/api/v1/state", "/api/v1/config", "/metrics", "/api/v1/kinematics"}) {
    const auto r = Get(client, path);
    EXPECT_EQ(r.status, 401) << path;
    EXPECT_EQ(Get(client, path, Bearer(kToken)).status, 200) << path;
  }
  EXPECT_EQ(Get(client, "/healthz").status, 200);
  EXPECT_EQ(Get(client, "/readyz").status, 200);
  EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.1}}).status, 401);
  EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.1}}, Bearer(kToken)).status, 200);
}

TEST(TokenFromConfig, EnvironmentOverridesTheConfigToken) {
  json config = DefaultConfig();
  config["server"] = {{"token", "from-file"}};
  MecanumdProcess server(ProcessOptions().WithConfig(config).WithEnv("MECANUMD_TOKEN", "from-env"));
  httplib::Client client = server.Client();
  EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/stop", json::object(), Bearer("from-file")).status, 401);
  EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/stop", json::object(), Bearer("from-env")).status, 200);
}


}  // namespace
}  // namespace mecanumd::server_test
