// End to end: the real mecanumd binary (--port 0 --ws-port 0), a real
// WebSocket client, and the REST API (cpp-httplib) for comparison.
#include "tests/server/support/mecanumd_process.hpp"
#include "tests/server/ws/ws_test_client.hpp"

#include <httplib.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <regex>
#include <thread>

namespace mecanumd::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

class WsEndToEnd : public ::testing::Test {
 protected:
  void Launch(json config, server_test::ProcessOptions options = {}) {
    process_ = std::make_unique<server_test::MecanumdProcess>(options.WithConfig(std::move(config)));
    http_ = std::make_unique<httplib::Client>("127.0.0.1", process_->port());
    http_->set_read_timeout(2, 0);
  }
  void TearDown() override { process_.reset(); }

  json State() {
    auto res = http_->Get("/api/v1/state");
    if (!res || res->status != 200) return nullptr;
    return json::parse(res->body);
  }

  // A Prometheus sample from /metrics (-1 if absent).
  double Metric(const std::string& name) {
    auto res = http_->Get("/metrics");
    if (!res) return -1;
    std::smatch m;
    const std::regex line("\\n" + name + " ([0-9.e+]+)");
    return std::regex_search(res->body, m, line) ? std::stod(m[1]) : -1;
  }

  std::unique_ptr<WsTestClient> Connect(WsClientOptions options = {}) {
    auto c = std::make_unique<WsTestClient>();
    EXPECT_EQ(c->Connect(process_->ws_port(), options), 101);
    if (options.read) {
      EXPECT_TRUE(c->NextOfType("hello"));
    }
    return c;
  }

  std::unique_ptr<server_test::MecanumdProcess> process_;
  std::unique_ptr<httplib::Client> http_;
};

TEST_F(WsEndToEnd, TelemetryAt50HzHasExactlyTheFieldsOfRestState) {
  Launch(server_test::DefaultConfig());
  auto c = Connect();
  c->Send(R"({"type":"subscribe","rate_hz":50,"id":1})");
  ASSERT_TRUE(c->NextOfType("ack"));
  const double measured = c->MeasureTelemetryRate(300ms, 3s);  // a wide band; bench/ measures precisely
  EXPECT_GT(measured, 25.0);
  EXPECT_LT(measured, 75.0);

  auto telemetry = c->NextOfType("telemetry");
  ASSERT_TRUE(telemetry);
  telemetry->erase("type");
  const json state = State();
  ASSERT_TRUE(state.is_object());
  EXPECT_EQ(KeyPaths(*telemetry), KeyPaths(state));
  EXPECT_GT(Metric("mecanumd_websocket_telemetry_sent_total"), 100);
}

TEST_F(WsEndToEnd, TwistMovesTheRobotAndClosingTheConnectionStopsIt) {
  Launch(server_test::DefaultConfig());
  auto c = Connect();
  c->Send(R"({"type":"twist","vx":0.4,"wz":0.2,"id":"go"})");
  auto ack = c->NextReply();
  ASSERT_TRUE(ack);
  ASSERT_EQ((*ack)["type"], "ack") << ack->dump();
  EXPECT_EQ((*ack)["accepted"], true);

  // Keep commanding (the watchdog is 0.5 s) and watch it move through REST.
  json s;
  const auto deadline = Clock::now() + 2s;
  while (Clock::now() < deadline) {
    s = State();
    if (s.is_object() && s["mode"] == "moving" && s["pose"]["x"].get<double>() > 0.05) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(s["mode"], "moving") << s.dump();
  EXPECT_GT(s["pose"]["x"].get<double>(), 0.05);
  EXPECT_GT(s["twist"]["vx"].get<double>(), 0.3);

  c->Close();
  const auto closed_at = Clock::now();
  while (Clock::now() - closed_at < 3s) {
    s = State();
    if (s.is_object() && s["reason"] == "commander_disconnected") break;
    std::this_thread::sleep_for(1ms);
  }
  const auto elapsed = Clock::now() - closed_at;
  EXPECT_EQ(s["reason"], "commander_disconnected") << s.dump();
  EXPECT_TRUE(s["mode"] == "stopping" || s["mode"] == "idle") << s["mode"];
  std::cout << "stop seen through REST " << std::chrono::duration<double, std::milli>(elapsed).count() << " ms after close\n";
  EXPECT_LT(elapsed, 3s);  // "it stops at all" (the figure above is printed; bench/ measures it)
}

TEST_F(WsEndToEnd, ClientsThatNeverReadAreClosedAndMemoryStaysBounded) {
  json config = server_test::DefaultConfig();
  config["websocket"] = {{"backlog_close_s", 1.0}, {"max_clients", 16}};
  server_test::ProcessOptions options;
#if defined(__SANITIZE_ADDRESS__)
  // ASan keeps freed memory resident (its quarantine, 256 MiB by default), so
  // RSS would measure ASan; without the quarantine (and its fake stacks for
  // use-after-return) it measures the server.
  const char* asan = std::getenv("ASAN_OPTIONS");
  options.WithEnv("ASAN_OPTIONS", std::string(asan != nullptr ? asan : "") + ":quarantine_size_mb=0:thread_local_quarantine_size_kb=0:detect_stack_use_after_return=0");
#endif
  Launch(config, options);
  auto healthy = Connect();
  healthy->Send(R"({"type":"subscribe","rate_hz":50})");
  // Baseline: the loop's overruns over 3 s with only the healthy client (the
  // test machine may be busy with other work; what matters is the difference).
  const auto baseline_0 = State()["loop"]["overruns"].get<std::uint64_t>();
  std::this_thread::sleep_for(3s);
  const auto overruns_before = State()["loop"]["overruns"].get<std::uint64_t>();
  const double baseline_per_s = static_cast<double>(overruns_before - baseline_0) / 3.0;
  const long rss_before = server_test::VmRssKiB(process_->pid()).value_or(-1);

  constexpr int kStuck = 8;
  std::vector<std::unique_ptr<WsTestClient>> stuck;
  WsClientOptions o;
  o.read = false;
  o.rcvbuf_bytes = 8192;  // small, but not so small that the client kernel's pruning disturbs this machine
  for (int i = 0; i < kStuck; ++i) {
    stuck.push_back(Connect(o));
    stuck.back()->Send(R"({"type":"subscribe","rate_hz":200})");
    // and a stream of requests whose replies it will never read
    for (int k = 0; k < 200; ++k) stuck.back()->Send(R"({"type":"ping","id":"0123456789abcdef0123456789abcdef"})");
  }
  const auto t0 = Clock::now();
  long rss_peak = rss_before;
  const auto deadline = Clock::now() + 20s;
  while (Metric("mecanumd_websocket_clients_closed_backpressure_total") < kStuck && Clock::now() < deadline) {
    rss_peak = std::max(rss_peak, server_test::VmRssKiB(process_->pid()).value_or(0));
    std::this_thread::sleep_for(50ms);
  }
  const auto t1 = Clock::now();
  EXPECT_EQ(Metric("mecanumd_websocket_clients_closed_backpressure_total"), kStuck);
  EXPECT_GT(Metric("mecanumd_websocket_telemetry_dropped_total"), 0);
  const double seconds = std::chrono::duration<double>(t1 - t0).count();
  const double rate = static_cast<double>(healthy->CountTelemetry(t0, t1)) / seconds;
  std::cout << kStuck << " stuck clients closed after " << seconds << " s; healthy client " << rate
            << " msg/s; VmRSS " << rss_before << " -> peak " << rss_peak << " KiB\n";
  EXPECT_GT(rate, 25.0);  // a wide band: the healthy client keeps being served
  EXPECT_LT(rate, 75.0);
  EXPECT_LT(rss_peak - rss_before, 8 * 1024) << "server memory grew by more than 8 MiB";
  const auto overruns_after = State()["loop"]["overruns"].get<std::uint64_t>();
  const double during_per_s = static_cast<double>(overruns_after - overruns_before) / seconds;
  // A quiet window after, too: the machine's own noise is the larger of the two.
  std::this_thread::sleep_for(3s);
  const double after_per_s = static_cast<double>(State()["loop"]["overruns"].get<std::uint64_t>() - overruns_after) / 3.0;
  std::cout << "loop overruns/s: " << baseline_per_s << " before, " << during_per_s << " with stuck clients, " << after_per_s
            << " after (realtime " << State()["loop"]["realtime"] << ")\n";
  // Overruns are printed, not asserted (they measure the machine; bench/ws_bench.sh compares with cyclictest).
  EXPECT_FALSE(healthy->closed());
  // Server side, every stuck connection is gone (its slot freed) once the
  // close grace has passed. (The stuck clients themselves may take long to
  // see it: with a 2 KiB receive buffer their kernel drops segments and the
  // server's TCP backs off its retransmissions; the in-process test checks
  // the close code with a client that reads promptly.)
  const auto freed = Clock::now() + 5s;
  while (Metric("mecanumd_websocket_clients") != 1 && Clock::now() < freed) std::this_thread::sleep_for(50ms);
  EXPECT_EQ(Metric("mecanumd_websocket_clients"), 1);
}

TEST_F(WsEndToEnd, TokenFromTheConfigGuardsTheUpgrade) {
  json config = server_test::DefaultConfig();
  config["server"] = {{"token", "e2e-secret"}};
  Launch(config);
  WsTestClient none;
  EXPECT_EQ(none.Connect(process_->ws_port()), 401);
  WsTestClient query;
  WsClientOptions q;
  q.target = "/api/v1/ws?token=e2e-secret";
  EXPECT_EQ(query.Connect(process_->ws_port(), q), 101);
  WsTestClient header;
  WsClientOptions h;
  h.bearer = "e2e-secret";
  EXPECT_EQ(header.Connect(process_->ws_port(), h), 101);
  WsTestClient wrong_path;
  WsClientOptions p;
  p.target = "/ws";
  p.bearer = "e2e-secret";
  EXPECT_EQ(wrong_path.Connect(process_->ws_port(), p), 404);
}

}  // namespace
}  // namespace mecanumd::test
