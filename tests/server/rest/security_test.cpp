// Issue 8's attacks, each against the real binary: the attack is refused with
// the right status and JSON error and changes nothing (state, config, pose);
// the same request from an allowed origin, or from curl without an Origin,
// still works. The slow-client and body-size limits live in edge_limits_test.

#include "tests/server/support/mecanumd_process.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* kAttacker = "http://attacker.example";

httplib::Headers FromOrigin(const std::string& origin) { return {{"Origin", origin}}; }

std::string OwnOrigin(const MecanumdProcess& server) { return "http://127.0.0.1:" + std::to_string(server.port()); }

void ExpectError(const JsonReply& reply, int status, const std::string& code) {
  EXPECT_EQ(reply.status, status) << reply.raw;
  ASSERT_TRUE(reply.body.is_object()) << reply.raw;
  EXPECT_EQ(reply.body["error"]["code"], code) << reply.raw;
  EXPECT_FALSE(reply.body["error"]["message"].get<std::string>().empty());
}

// Drives for a moment and lets the robot stop, so the pose is away from zero.
json DriveAndStop(httplib::Client& client) {
  EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}, {"wz", 0.5}}).status, 200);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "").status, 200);
  return WaitForState(client, [](const json& s) { return s["mode"] == "idle"; }, 3s);
}

TEST(Security, DnsRebindingHostIsRefusedOnReadsAndWrites) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  const httplib::Headers rebound{{"Host", "attacker.example:" + std::to_string(server.port())}};

  const JsonReply state = Get(client, "/api/v1/state", rebound);
  ExpectError(state, 421, "host_not_allowed");
  EXPECT_EQ(state.body["error"]["field"], "Host");
  EXPECT_NE(state.body["error"]["message"].get<std::string>().find("server.allowed_hosts"), std::string::npos);
  ExpectError(Get(client, "/", rebound), 421, "host_not_allowed");  // the dashboard's files too

  const json before = Get(client, "/api/v1/config").body;
  ExpectError(SendJson(client, "PATCH", "/api/v1/config", {{"limits", {{"watchdog_s", 0.2}}}}, rebound), 421, "host_not_allowed");
  ExpectError(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}, rebound), 421, "host_not_allowed");
  EXPECT_EQ(Get(client, "/api/v1/config").body, before);
  EXPECT_EQ(Get(client, "/api/v1/state").body["mode"], "idle");

  // The names it does answer to.
  for (const std::string host : {"127.0.0.1", "localhost", "[::1]"}) {
    EXPECT_EQ(Get(client, "/api/v1/state", {{"Host", host + ":" + std::to_string(server.port())}}).status, 200) << host;
  }
}

TEST(Security, AllowedHostsFromConfigFlagAndEnvironment) {
  json config = DefaultConfig();
  config["server"]["allowed_hosts"] = json::array({"robot-a.lan"});
  MecanumdProcess server(ProcessOptions()
                             .WithConfig(config)
                             .WithArgs({"--allowed-host", "robot-b.lan"})
                             .WithEnv("MECANUMD_ALLOWED_HOSTS", "robot-c.lan, robot-d.lan"));
  httplib::Client client = server.Client();
  for (const std::string host : {"robot-a.lan", "robot-b.lan", "ROBOT-C.lan", "robot-d.lan:80"}) {
    EXPECT_EQ(Get(client, "/api/v1/state", {{"Host", host}}).status, 200) << host;
  }
  EXPECT_EQ(Get(client, "/api/v1/state", {{"Host", "robot-e.lan"}}).status, 421);
  // ... and the dashboard served under such a name is its own origin.
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "", "text/plain",
                 {{"Host", "robot-b.lan:" + std::to_string(server.port())},
                  {"Origin", "http://robot-b.lan:" + std::to_string(server.port())}})
                .status,
            200);
  const json effective = Get(client, "/api/v1/config").body;
  EXPECT_EQ(effective["server"]["allowed_hosts"], json::array({"robot-a.lan", "robot-b.lan", "robot-c.lan", "robot-d.lan"}));
}

TEST(Security, CrossSiteSimpleRequestsAreRefusedAndChangeNothing) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  const json moved = DriveAndStop(client);
  const double x = moved["pose"]["x"].get<double>();
  ASSERT_GT(std::abs(x), 0.01) << moved.dump();

  // Faults: a scripted-free run has none; what matters is the refusal and that the pose is intact.
  for (const std::string path : {"/api/v1/faults/clear", "/api/v1/odometry/reset", "/api/v1/cmd/stop", "/api/v1/estop"}) {
    const JsonReply reply = Send(client, "POST", path, "", "text/plain", FromOrigin(kAttacker));
    ExpectError(reply, 403, "origin_not_allowed");
    EXPECT_EQ(reply.body["error"]["field"], "Origin");
  }
  ExpectError(Send(client, "DELETE", "/api/v1/estop", "", "text/plain", FromOrigin(kAttacker)), 403, "origin_not_allowed");
  // A body and a JSON type change nothing about it.
  ExpectError(Send(client, "POST", "/api/v1/cmd/twist", R"({"vx":0.3})", "text/plain", FromOrigin(kAttacker)), 403,
              "origin_not_allowed");
  ExpectError(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}, FromOrigin(kAttacker)), 403, "origin_not_allowed");
  ExpectError(Send(client, "POST", "/api/v1/cmd/stop", "", "text/plain", FromOrigin("null")), 403, "origin_not_allowed");
  // Another page on the same machine is another origin.
  ExpectError(Send(client, "POST", "/api/v1/cmd/stop", "", "text/plain", FromOrigin("http://127.0.0.1:1")), 403,
              "origin_not_allowed");

  const json after = Get(client, "/api/v1/state").body;
  EXPECT_EQ(after["mode"], "idle");
  EXPECT_FALSE(after["estop"].get<bool>());
  // (The simulated wheels still coast a little after "idle", so near, not equal; a reset would put it at 0.)
  EXPECT_NEAR(after["pose"]["x"].get<double>(), x, 0.005) << "odometry was reset by a cross-site request";

  // The dashboard's own origin, and curl without an Origin, still work.
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "", "text/plain", FromOrigin(OwnOrigin(server))).status, 200);
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "",
                 "text/plain", FromOrigin("http://localhost:" + std::to_string(server.port())))
                .status,
            200);
  EXPECT_EQ(Send(client, "POST", "/api/v1/odometry/reset", "", "").status, 200);
  const json reset = WaitForState(client, [](const json& s) { return std::abs(s["pose"]["x"].get<double>()) < 0.005; }, 2s);
  EXPECT_LT(std::abs(reset["pose"]["x"].get<double>()), 0.005);
  // Reads from any page stay readable only by that page's same-origin rules (no CORS headers are sent).
  const JsonReply read = Get(client, "/api/v1/state", FromOrigin(kAttacker));
  EXPECT_EQ(read.status, 200);
  EXPECT_EQ(read.headers.count("Access-Control-Allow-Origin"), 0U);
}

TEST(Security, AllowedOriginsAdmitAConfiguredPage) {
  json config = DefaultConfig();
  config["server"]["allowed_origins"] = json::array({"https://ops.example"});
  MecanumdProcess server(ProcessOptions().WithConfig(config).WithEnv("MECANUMD_ALLOWED_ORIGINS", "http://10.9.9.9:3000"));
  httplib::Client client = server.Client();
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "", "text/plain", FromOrigin("https://ops.example")).status, 200);
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "", "text/plain", FromOrigin("http://10.9.9.9:3000")).status, 200);
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "", "text/plain", FromOrigin("http://ops.example")).status, 403);
}

TEST(Security, BadAllowListsRefuseToStartNamingTheSource) {
  json config = DefaultConfig();
  config["server"]["allowed_origins"] = json::array({"https://ops.example/path"});
  const RunResult bad_file = RunToExit({"--config", WriteTempConfig(config), "--port", "0", "--ws-port", "0"});
  EXPECT_EQ(bad_file.exit_code, 1) << bad_file.output;
  EXPECT_NE(bad_file.output.find("/server/allowed_origins/0: must be an origin"), std::string::npos) << bad_file.output;

  const RunResult bad_env = RunToExit({"--port", "0", "--ws-port", "0"}, {{"MECANUMD_ALLOWED_HOSTS", "ok.lan,http://x"}});
  EXPECT_EQ(bad_env.exit_code, 2) << bad_env.output;
  EXPECT_NE(bad_env.output.find("MECANUMD_ALLOWED_HOSTS: \"http://x\""), std::string::npos) << bad_env.output;

  const RunResult bad_flag = RunToExit({"--port", "0", "--ws-port", "0", "--allowed-origin", "robot.lan"});
  EXPECT_EQ(bad_flag.exit_code, 2) << bad_flag.output;
  EXPECT_NE(bad_flag.output.find("--allowed-origin: \"robot.lan\""), std::string::npos) << bad_flag.output;
}

TEST(Security, TokenFileIsReadAndEnvTokenWins) {
  const std::string dir = MakeTempDir();
  const std::string path = dir + "/token";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("from-file-secret\n", f);
    std::fclose(f);
  }
  MecanumdProcess server(ProcessOptions().WithEnv("MECANUMD_TOKEN_FILE", path));
  httplib::Client client = server.Client();
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "").status, 401);
  EXPECT_EQ(Send(client, "POST", "/api/v1/cmd/stop", "", "", {{"Authorization", "Bearer from-file-secret"}}).status, 200);

  const RunResult missing = RunToExit({"--port", "0", "--ws-port", "0"}, {{"MECANUMD_TOKEN_FILE", dir + "/absent"}});
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("MECANUMD_TOKEN_FILE: cannot read"), std::string::npos) << missing.output;
}

// ---- the live-config envelope ----

TEST(Envelope, PatchesPastTheStartUpLimitsAreRefusedAndChangeNothing) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  const json before = Get(client, "/api/v1/config").body;
  ASSERT_TRUE(before.contains("envelope")) << before.dump();
  EXPECT_EQ(before["envelope"]["limits"]["estop_decel_rad_s2"], 400);
  EXPECT_EQ(before["envelope"]["limits"]["watchdog_s"], 0.5);
  EXPECT_EQ(before["envelope"]["wheels"][0]["max_wheel_speed_rad_s"], 30);
  EXPECT_EQ(before["envelope"]["wheels"][0]["name"], "front_left");

  const json fast_wheels = {{"wheels", json::array({{{"max_wheel_speed_rad_s", 1e5}}, {{"max_wheel_speed_rad_s", 1e5}},
                                                   {{"max_wheel_speed_rad_s", 1e5}}, {{"max_wheel_speed_rad_s", 1e5}}})}};
  const struct {
    json patch;
    std::string field;
  } cases[] = {
      {{{"limits", {{"estop_decel_rad_s2", 1e-9}}}}, "/limits/estop_decel_rad_s2"},
      {{{"limits", {{"stop_decel_rad_s2", 1}}}}, "/limits/stop_decel_rad_s2"},
      {{{"limits", {{"watchdog_s", 60}}}}, "/limits/watchdog_s"},
      {fast_wheels, "/wheels/0/max_wheel_speed_rad_s"},
      {{{"wheels", json::array({json::object(), json::object(), {{"max_accel_rad_s2", 61}}, json::object()})}}, "/wheels/2/max_accel_rad_s2"},
      // A legal change and an illegal one together: all or nothing.
      {{{"limits", {{"watchdog_s", 0.2}, {"estop_decel_rad_s2", 100}}}}, "/limits/estop_decel_rad_s2"},
  };
  for (const auto& c : cases) {
    const JsonReply reply = SendJson(client, "PATCH", "/api/v1/config", c.patch);
    ExpectError(reply, 422, "outside_envelope");
    EXPECT_EQ(reply.body["error"]["field"], c.field) << reply.raw;
    EXPECT_NE(reply.body["error"]["message"].get<std::string>().find("restart with a new config file"), std::string::npos);
  }
  EXPECT_EQ(Get(client, "/api/v1/config").body, before);
  // The loop kept its limits too: the wheel limit in the state is still 30.
  EXPECT_EQ(Get(client, "/api/v1/state").body["wheels"][0]["limit_rad_s"], 30);
}

TEST(Envelope, TighteningAndRestoringUpToTheEnvelopeWork) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  const json tighten = {{"limits", {{"watchdog_s", 0.2}, {"estop_decel_rad_s2", 800}}},
                        {"wheels", json::array({{{"max_wheel_speed_rad_s", 10}}, json::object(), json::object(), json::object()})}};
  const JsonReply tightened = SendJson(client, "PATCH", "/api/v1/config", tighten);
  ASSERT_EQ(tightened.status, 200) << tightened.raw;
  EXPECT_EQ(tightened.body["limits"]["watchdog_s"], 0.2);
  EXPECT_EQ(tightened.body["envelope"]["limits"]["watchdog_s"], 0.5);  // the envelope does not move
  const json state = WaitForState(client, [](const json& s) { return s["wheels"][0]["limit_rad_s"] == 10; }, 2s);
  EXPECT_EQ(state["wheels"][0]["limit_rad_s"], 10);
  // The WebSocket and the kinematics endpoints read the same limits (one source of truth).
  EXPECT_EQ(Get(client, "/api/v1/kinematics").body["wheels"][0]["limit_rad_s"], 10);

  const json restore = {{"limits", {{"watchdog_s", 0.5}, {"estop_decel_rad_s2", 400}}},
                        {"wheels", json::array({{{"max_wheel_speed_rad_s", 30}}, json::object(), json::object(), json::object()})}};
  ASSERT_EQ(SendJson(client, "PATCH", "/api/v1/config", restore).status, 200);
  EXPECT_EQ(WaitForState(client, [](const json& s) { return s["wheels"][0]["limit_rad_s"] == 30; }, 2s)["wheels"][0]["limit_rad_s"], 30);
  const JsonReply beyond = SendJson(client, "PATCH", "/api/v1/config", {{"wheels", json::array({{{"max_wheel_speed_rad_s", 30.001}}, json::object(), json::object(), json::object()})}});
  ExpectError(beyond, 422, "outside_envelope");
}

// ---- the e-stop: its own path, and replies that agree with it ----

TEST(EStop, EveryReplyAfterTheEStopsAnswerAgreesWithIt) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  for (int round = 0; round < 20; ++round) {
    ASSERT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.2}}).status, 200);
    ASSERT_EQ(Send(client, "POST", "/api/v1/estop", "").status, 200);
    const JsonReply twist = SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.2}});
    ExpectError(twist, 409, "estop_latched");
    const JsonReply wheels = SendJson(client, "POST", "/api/v1/cmd/wheels", {{"wheel_speeds_rad_s", {1, 1, 1, 1}}});
    ExpectError(wheels, 409, "estop_latched");
    ASSERT_EQ(Send(client, "DELETE", "/api/v1/estop", "").status, 200);
    const JsonReply after_clear = SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.2}});
    EXPECT_EQ(after_clear.status, 200) << "round " << round << ": " << after_clear.raw;
  }
  ASSERT_EQ(Send(client, "POST", "/api/v1/estop", "").status, 200);
  const json st = WaitForState(client, [](const json& s) { return s["mode"] == "estop"; }, 2s);
  EXPECT_EQ(st["mode"], "estop");
  EXPECT_TRUE(st["estop"].get<bool>());
}

// ---- drive feedback is checked ----

class InvalidFeedback : public ::testing::TestWithParam<const char*> {};

TEST_P(InvalidFeedback, StopsEveryWheelAndNamesTheWheel) {
  json config = DefaultConfig();
  config["drive"]["sim"]["faults"] = json::array({{{"wheel", "rear_right"}, {"fault", GetParam()}, {"at_s", 0.8}}});
  MecanumdProcess server(ProcessOptions().WithConfig(config));
  httplib::Client client = server.Client();
  // Moving when the bad value arrives (the command is renewed within the watchdog).
  const auto until = std::chrono::steady_clock::now() + 5s;
  json st;
  while (std::chrono::steady_clock::now() < until) {
    SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}});
    st = Get(client, "/api/v1/state").body;
    if (st["mode"] == "fault") break;
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_EQ(st["mode"], "fault") << st.dump();
  EXPECT_EQ(st["wheels"][2]["name"], "rear_right") << st.dump();
  EXPECT_EQ(st["wheels"][2]["fault"], "invalid_feedback") << st.dump();
  EXPECT_TRUE(st["wheels"][0]["fault"].is_null()) << st.dump();
  for (const auto& w : st["wheels"]) EXPECT_EQ(w["command_rad_s"], 0.0) << st.dump();
  // Nothing non-finite reached odometry or the measured twist.
  EXPECT_TRUE(st["pose"]["x"].is_number()) << st.dump();
  EXPECT_TRUE(st["measured_twist"]["vx"].is_number()) << st.dump();
  ExpectError(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}), 409, "fault_active");
  // A clear ends it (the scripted corruption was not persistent).
  EXPECT_EQ(Send(client, "POST", "/api/v1/faults/clear", "").status, 200);
  EXPECT_EQ(WaitForState(client, [](const json& s) { return s["mode"] == "idle"; }, 2s)["mode"], "idle");
}

INSTANTIATE_TEST_SUITE_P(Kinds, InvalidFeedback, ::testing::Values("nan_speed", "impossible_speed", "nan_position"));

}  // namespace
}  // namespace mecanumd::server_test
