// Faults against the real mecanumd binary that only a whole process shows:
// SIGTERM while moving, the process frozen (SIGSTOP) and resumed, a
// WebSocket commander whose TCP connection drops, and the HTTP and WebSocket
// side flooded while the loop must keep cycling and its watchdog acting.
// Behaviour only: no latency, rate or overrun count is asserted beyond
// "it happens", with deadlines far from the expected figures.

#include "tests/server/support/mecanumd_process.hpp"
#include "tests/server/ws/ws_test_client.hpp"

#include <signal.h>

#include <gtest/gtest.h>

#include <atomic>
#include <regex>
#include <thread>
#include <vector>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

double MaxWheelCommand(const json& state) {
  double m = 0.0;
  for (const auto& w : state["wheels"]) m = std::max(m, std::abs(w["command_rad_s"].get<double>()));
  return m;
}

// Drives forward until the wheels turn, re-sending within the watchdog.
json DriveUntilMoving(httplib::Client& client, double vx) {
  json s;
  const auto deadline = Clock::now() + 5s;
  while (Clock::now() < deadline) {
    EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", vx}}).status, 200);
    s = Get(client, "/api/v1/state").body;
    if (s["mode"] == "moving" && s["wheels"][0]["measured_rad_s"].get<double>() > 3.0) break;
    std::this_thread::sleep_for(50ms);
  }
  return s;
}

TEST(ProcessFaults, SigtermWhileMovingBringsTheWheelsToZeroBeforeExit) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  const json moving = DriveUntilMoving(client, 0.3);
  ASSERT_EQ(moving["mode"], "moving") << moving.dump();
  ASSERT_GT(moving["wheels"][0]["measured_rad_s"].get<double>(), 3.0);

  EXPECT_EQ(server.Terminate(), 0);
  const std::string out = server.Output();
  const auto received = out.find("shutting down");
  ASSERT_NE(received, std::string::npos) << out;
  std::smatch m;
  const std::regex stopped(R"(stopped: wheels commanded ([0-9.e+-]+) rad/s and measured ([0-9.e+-]+) rad/s at most)");
  const std::string after = out.substr(received);
  ASSERT_TRUE(std::regex_search(after, m, stopped)) << out;
  EXPECT_EQ(std::stod(m[1]), 0.0) << m[0];
  // The simulated wheels follow the command with a lag: they are still, or
  // nearly, not at the ~6 rad/s they were turning at.
  EXPECT_LT(std::stod(m[2]), 0.5) << m[0];
}

TEST(ProcessFaults, FrozenForASecondNoCatchUpBurstAndTheStaleCommandIsNotObeyed) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  const json moving = DriveUntilMoving(client, 0.2);
  ASSERT_EQ(moving["mode"], "moving") << moving.dump();
  // The freeze (1 s) is longer than the watchdog, so the command is stale when the process resumes.
  ASSERT_LT(Get(client, "/api/v1/config").body["limits"]["watchdog_s"].get<double>(), 0.9);
  const double rate_hz = Get(client, "/api/v1/config").body["loop"]["rate_hz"].get<double>();

  // One last command, the state it left, then the process frozen.
  ASSERT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.2}}).status, 200);
  // Freeze only once the loop has taken it (on a loaded machine the reply can
  // come before the loop's next cycle; a command still queued during the
  // freeze is taken, fresh, after it).
  const json before = WaitForState(client, [](const json& st) { return st["command"]["age_s"].get<double>() < 0.05; }, 2s);
  const auto frozen_at = Clock::now();
  ASSERT_EQ(kill(server.pid(), SIGSTOP), 0);
  std::this_thread::sleep_for(1s);
  ASSERT_EQ(kill(server.pid(), SIGCONT), 0);

  // Everything the state says in the next second.
  std::vector<json> after;
  const auto until = Clock::now() + 1s;
  while (Clock::now() < until) {
    const JsonReply r = Get(client, "/api/v1/state");
    if (r.status == 200) after.push_back(r.body);
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_FALSE(after.empty());
  const double t0 = before["time_s"].get<double>();
  bool saw_resumed = false;
  bool saw_watchdog = false;
  for (const json& s : after) {
    const double t = s["time_s"].get<double>();
    if (t < t0 + 0.9) continue;  // a snapshot from before the freeze
    saw_resumed = true;
    // The loop's clock went on through the freeze, so the command was over
    // the watchdog's age at the first cycle after it: it is never followed.
    EXPECT_EQ(s["command"]["kind"], "none") << s.dump();
    EXPECT_NE(s["mode"], "moving") << s.dump();
    EXPECT_LE(MaxWheelCommand(s), MaxWheelCommand(before) + 1e-9) << s.dump();
    saw_watchdog = saw_watchdog || s["reason"] == "watchdog_expired";
  }
  EXPECT_TRUE(saw_resumed) << "no state from after the freeze";
  EXPECT_TRUE(saw_watchdog) << after.back().dump();

  // No catch-up: the missed second is skipped (counted as overruns), not
  // replayed in a burst. Without skipping, the cycles would be rate x wall time.
  const json& last = after.back();
  const double wall_s = std::chrono::duration<double>(Clock::now() - frozen_at).count();
  const auto cycles = last["loop"]["cycles"].get<double>() - before["loop"]["cycles"].get<double>();
  EXPECT_LT(cycles, rate_hz * (wall_s - 0.5)) << "cycles " << cycles << " over " << wall_s << " s of wall time";
  EXPECT_GT(cycles, 0.0);
  EXPECT_GT(last["loop"]["overruns"].get<double>(), before["loop"]["overruns"].get<double>());
}

TEST(ProcessFaults, DroppedWebSocketCommanderStopsTheRobot) {
  MecanumdProcess server;
  httplib::Client client = server.Client();
  test::WsTestClient ws;
  ASSERT_EQ(ws.Connect(server.ws_port()), 101);
  ASSERT_TRUE(ws.NextOfType("hello"));
  json s;
  const auto deadline = Clock::now() + 5s;
  while (Clock::now() < deadline) {
    ws.Send(R"({"type":"twist","vx":0.3})");
    s = Get(client, "/api/v1/state").body;
    if (s["mode"] == "moving" && s["twist"]["vx"].get<double>() > 0.2) break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(s["mode"], "moving") << s.dump();

  ws.Abort();  // TCP gone without a closing handshake (cable, crash, Wi-Fi)
  const auto dropped_at = Clock::now();
  while (Clock::now() - dropped_at < 3s) {
    s = Get(client, "/api/v1/state").body;
    if (s["reason"] == "commander_disconnected") break;
    std::this_thread::sleep_for(2ms);
  }
  // The disconnect stopped it, not the watchdog (which would say watchdog_expired).
  EXPECT_EQ(s["reason"], "commander_disconnected") << s.dump();
  EXPECT_TRUE(s["mode"] == "stopping" || s["mode"] == "idle") << s.dump();
}

TEST(ProcessFaults, FloodedHttpAndWebSocketSideTheLoopCyclesAndItsWatchdogActs) {
  MecanumdProcess server;
  std::atomic<bool> stop{false};
  std::atomic<long> requests{0};
  std::vector<std::thread> flood;
  // HTTP: reads, refused bodies and garbage from several connections at once.
  for (int t = 0; t < 4; ++t) {
    flood.emplace_back([&, t] {
      httplib::Client c = server.Client();
      while (!stop.load()) {
        if (t % 2 == 0) {
          (void)Get(c, "/api/v1/state");
        } else {
          (void)Send(c, "POST", "/api/v1/cmd/twist", R"({"vx":"fast"})");
        }
        requests.fetch_add(1);
      }
    });
  }
  // WebSocket: two clients sending pings as fast as they can, one never reading.
  auto reader = std::make_unique<test::WsTestClient>();
  auto stuck = std::make_unique<test::WsTestClient>();
  ASSERT_EQ(reader->Connect(server.ws_port()), 101);
  test::WsClientOptions no_read;
  no_read.read = false;
  no_read.rcvbuf_bytes = 8192;
  ASSERT_EQ(stuck->Connect(server.ws_port(), no_read), 101);
  flood.emplace_back([&] {
    while (!stop.load()) {
      reader->Send(R"({"type":"ping","id":1})");
      stuck->Send(R"({"type":"ping","id":2})");
      std::this_thread::sleep_for(100us);
    }
  });

  // Under the flood: one command, then none; the loop must go on and the
  // watchdog end it.
  httplib::Client client = server.Client();
  std::this_thread::sleep_for(300ms);
  JsonReply twist;
  for (int i = 0; i < 50 && twist.status != 200; ++i) twist = SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.2}});
  ASSERT_EQ(twist.status, 200) << twist.raw;
  const JsonReply first = Get(client, "/api/v1/state");
  std::this_thread::sleep_for(1500ms);
  const JsonReply second = Get(client, "/api/v1/state");
  stop.store(true);
  for (auto& t : flood) t.join();
  ASSERT_EQ(first.status, 200) << first.raw;
  ASSERT_EQ(second.status, 200) << second.raw;

  EXPECT_GT(requests.load(), 100);
  const double cycles = second.body["loop"]["cycles"].get<double>() - first.body["loop"]["cycles"].get<double>();
  const double loop_s = second.body["time_s"].get<double>() - first.body["time_s"].get<double>();
  EXPECT_GT(cycles, 0.0);
  EXPECT_GT(loop_s, 1.0);
  // The watchdog acted on the loop's own time, flood or not.
  EXPECT_EQ(second.body["command"]["kind"], "none") << second.raw;
  EXPECT_EQ(second.body["reason"], "watchdog_expired") << second.raw;
  EXPECT_EQ(MaxWheelCommand(second.body), 0.0) << second.raw;
  // And the server answers normally afterwards.
  EXPECT_EQ(Get(client, "/healthz").status, 200);
}

}  // namespace
}  // namespace mecanumd::server_test
