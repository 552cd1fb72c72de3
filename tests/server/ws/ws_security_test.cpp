// The WebSocket side of issue 8, against the real binary: a page from another
// origin cannot open the socket (and so cannot drive), the dashboard's own
// origin and non-browser clients can; a flooding client is rate limited and
// cannot delay another client's e-stop.

#include "tests/server/support/mecanumd_process.hpp"
#include "tests/server/ws/ws_test_client.hpp"

#include <httplib.h>

#include <gtest/gtest.h>

#include <regex>
#include <thread>

namespace mecanumd::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

json State(httplib::Client& http) {
  auto res = http.Get("/api/v1/state");
  return res && res->status == 200 ? json::parse(res->body) : json(nullptr);
}

double Metric(httplib::Client& http, const std::string& name) {
  auto res = http.Get("/metrics");
  if (!res) return -1;
  std::smatch m;
  const std::regex line("\\n" + name + " ([0-9.e+]+)");
  return std::regex_search(res->body, m, line) ? std::stod(m[1]) : -1;
}

TEST(WsSecurity, ForeignOriginCannotUpgradeNorDrive) {
  server_test::MecanumdProcess server;
  httplib::Client http("127.0.0.1", server.port());
  for (const std::string origin : {"http://attacker.example", "null", "http://127.0.0.1:1"}) {
    WsTestClient c;
    WsClientOptions o;
    o.origin = origin;
    EXPECT_EQ(c.Connect(server.ws_port(), o), 403) << origin;
    const json body = json::parse(c.refusal_body(), nullptr, false);
    EXPECT_EQ(body["error"]["code"], "origin_not_allowed") << c.refusal_body();
  }
  // DNS rebinding on the WebSocket port.
  {
    WsTestClient c;
    WsClientOptions o;
    o.host_header = "attacker.example:" + std::to_string(server.ws_port());
    EXPECT_EQ(c.Connect(server.ws_port(), o), 421);
    EXPECT_EQ(json::parse(c.refusal_body(), nullptr, false)["error"]["code"], "host_not_allowed") << c.refusal_body();
  }
  EXPECT_EQ(State(http)["mode"], "idle");

  // The dashboard's page (the REST port's origin, by address or name) and a script without Origin drive.
  for (const std::optional<std::string>& origin :
       {std::optional<std::string>("http://127.0.0.1:" + std::to_string(server.port())),
        std::optional<std::string>("http://localhost:" + std::to_string(server.port())), std::optional<std::string>()}) {
    WsTestClient c;
    WsClientOptions o;
    o.origin = origin;
    ASSERT_EQ(c.Connect(server.ws_port(), o), 101) << origin.value_or("(none)");
    ASSERT_TRUE(c.NextOfType("hello"));
    c.SendJson({{"type", "twist"}, {"vx", 0.3}, {"id", 1}});
    const auto ack = c.NextReply();
    ASSERT_TRUE(ack);
    EXPECT_EQ((*ack)["type"], "ack") << ack->dump();
    c.SendJson({{"type", "stop"}});
    c.Close();
  }
}

TEST(WsSecurity, FloodingClientIsRateLimitedAndCannotDelayAnEStop) {
  json config = server_test::DefaultConfig();
  config["websocket"]["max_commands_per_s"] = 50;
  config["websocket"]["max_command_burst"] = 10;
  server_test::MecanumdProcess server(server_test::ProcessOptions().WithConfig(config));
  httplib::Client http("127.0.0.1", server.port());

  WsTestClient flooder;
  ASSERT_EQ(flooder.Connect(server.ws_port()), 101);
  ASSERT_TRUE(flooder.NextOfType("hello"));
  WsTestClient operator_client;
  ASSERT_EQ(operator_client.Connect(server.ws_port()), 101);
  ASSERT_TRUE(operator_client.NextOfType("hello"));

  // Far more twists than the budget allows, as fast as the socket takes them (fewer than the 256 unsent
  // replies after which the server closes a client that does not keep up).
  for (int i = 0; i < 200; ++i) flooder.SendJson({{"type", "twist"}, {"vx", 0.3}, {"id", i}});
  operator_client.SendJson({{"type", "estop"}, {"id", "stop-now"}});
  const auto ack = operator_client.NextReply(5s);
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)["type"], "ack") << ack->dump();
  const json st = server_test::WaitForState(http, [](const json& s) { return s["mode"] == "estop"; }, 2s);
  EXPECT_EQ(st["mode"], "estop") << st.dump();

  // Every later twist is refused, by the latch or the budget, never accepted.
  std::this_thread::sleep_for(300ms);  // the budget refills
  flooder.SendJson({{"type", "twist"}, {"vx", 0.3}, {"id", "after"}});
  bool saw_rate_limited = false;
  std::optional<json> after;
  for (int i = 0; i < 1000; ++i) {
    auto m = flooder.NextReply(3s);
    if (!m) break;
    if ((*m)["type"] == "error" && (*m)["code"] == "rate_limited") saw_rate_limited = true;
    if ((*m)["id"] == "after") {
      after = m;
      break;
    }
  }
  EXPECT_TRUE(saw_rate_limited);
  ASSERT_TRUE(after);
  EXPECT_EQ((*after)["type"], "error") << after->dump();
  EXPECT_EQ((*after)["code"], "estop_latched") << after->dump();
  EXPECT_GT(Metric(http, "mecanumd_websocket_messages_rate_limited_total"), 0);
  EXPECT_EQ(State(http)["mode"], "estop");
}

TEST(WsSecurity, AFloodingClientCanStillStopTheRobot) {
  json config = server_test::DefaultConfig();
  config["websocket"]["max_commands_per_s"] = 5;
  config["websocket"]["max_command_burst"] = 2;
  server_test::MecanumdProcess server(server_test::ProcessOptions().WithConfig(config));
  httplib::Client http("127.0.0.1", server.port());
  WsTestClient c;
  ASSERT_EQ(c.Connect(server.ws_port()), 101);
  ASSERT_TRUE(c.NextOfType("hello"));
  for (int i = 0; i < 50; ++i) c.SendJson({{"type", "ping"}, {"id", i}});
  c.SendJson({{"type", "estop"}, {"id", "e"}});
  std::optional<json> reply;
  for (int i = 0; i < 60; ++i) {
    reply = c.NextReply(3s);
    if (!reply || (*reply)["id"] == "e") break;
  }
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)["type"], "ack") << reply->dump();
  EXPECT_EQ(server_test::WaitForState(http, [](const json& s) { return s["mode"] == "estop"; }, 2s)["mode"], "estop");
}

}  // namespace
}  // namespace mecanumd::test
