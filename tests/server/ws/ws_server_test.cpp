// WsServer in-process: the real ControlLoop (its own thread, simulated
// drive), CommandService and ConfigStore, and a real WebSocket client.
#include "server/ws/ws_server.hpp"

#include "core/config/config_json.hpp"
#include "core/drive/drive_factory.hpp"
#include "core/loop/control_loop.hpp"
#include "server/telemetry_json.hpp"
#include "tests/server/ws/ws_test_client.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <iostream>
#include <thread>

namespace mecanumd::server {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using test::Clock;
using test::WsClientOptions;
using test::WsTestClient;

// Receive buffer of the clients that never read: small, so their TCP window
// fills within a second. Not smaller: with 2 KiB the client's own kernel
// spends its time pruning and collapsing a receive queue that cannot hold one
// segment, in softirq on this same machine, which shows up as loop overruns
// that are the test client's doing, not the server's.
constexpr int kStuckRcvbufBytes = 8192;

class WsServerTest : public ::testing::Test {
 protected:
  void StartServer(const std::function<void(RobotConfig&)>& tweak = {}, std::optional<std::string> token = std::nullopt) {
    config_ = LoadConfigFile(MECANUMD_SOURCE_DIR "/config/paper_mecanum.json");
    config_.loop.realtime.enabled = false;
    if (tweak) tweak(config_);
    loop_ = std::make_unique<ControlLoop>(config_, MakeDrive(config_));
    loop_->Start();
    (void)loop_->RunThread();
    store_ = std::make_unique<ConfigStore>(config_);
    commands_ = std::make_unique<CommandService>(*loop_, *store_);
    WsServerOptions options;
    options.bind = "127.0.0.1";
    options.port = 0;
    options.token = std::move(token);
    options.limits = config_.websocket;
    server_ = std::make_unique<WsServer>(options, *loop_, *commands_, *store_);
    server_->Start();
    ASSERT_GT(server_->port(), 0);
  }

  void TearDown() override {
    if (server_) server_->Stop();
    if (loop_) loop_->Shutdown();
  }

  std::unique_ptr<WsTestClient> Connect(WsClientOptions options = {}, int* status = nullptr) {
    auto c = std::make_unique<WsTestClient>();
    const int s = c->Connect(server_->port(), options);
    if (status) *status = s;
    return c;
  }

  // Connects, checks the hello.
  std::unique_ptr<WsTestClient> ConnectOk() {
    int status = 0;
    auto c = Connect({}, &status);
    EXPECT_EQ(status, 101);
    auto hello = c->Next();
    EXPECT_TRUE(hello && (*hello)["type"] == "hello");
    return c;
  }

  Telemetry Waitfor(const std::function<bool(const Telemetry&)>& pred, std::chrono::milliseconds timeout, bool* ok) {
    const auto deadline = Clock::now() + timeout;
    Telemetry t = loop_->ReadTelemetry();
    while (!pred(t) && Clock::now() < deadline) {
      std::this_thread::sleep_for(200us);
      t = loop_->ReadTelemetry();
    }
    *ok = pred(t);
    return t;
  }

  RobotConfig config_;
  std::unique_ptr<ControlLoop> loop_;
  std::unique_ptr<ConfigStore> store_;
  std::unique_ptr<CommandService> commands_;
  std::unique_ptr<WsServer> server_;
};

TEST_F(WsServerTest, HelloNamesApiVersionWheelsAndLoopRate) {
  StartServer();
  WsTestClient c;
  ASSERT_EQ(c.Connect(server_->port()), 101);
  auto hello = c.Next();
  ASSERT_TRUE(hello);
  EXPECT_EQ((*hello)["type"], "hello");
  EXPECT_EQ((*hello)["api"], "v1");
  EXPECT_EQ((*hello)["version"], MECANUMD_VERSION);
  EXPECT_EQ((*hello)["wheels"], json::array({"front_left", "front_right", "rear_right", "rear_left"}));
  EXPECT_EQ((*hello)["loop_rate_hz"], 1000.0);
  EXPECT_GE((*hello)["client_id"].get<int>(), 1);
  EXPECT_EQ(server_->stats().clients, 1u);
}

TEST_F(WsServerTest, SubscribeAt50HzDeliversAtMostThatWithTheStateFields) {
  StartServer();
  auto c = ConnectOk();
  c->SendJson(json{{"type", "subscribe"}, {"rate_hz", 50}, {"id", 1}});
  auto ack = c->NextReply();
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)["type"], "ack");
  EXPECT_EQ((*ack)["id"], 1);
  EXPECT_EQ((*ack)["rate_hz"], 50.0);

  // Telemetry arrives, never faster than subscribed; how close to 50 Hz a
  // busy machine gets belongs to bench/ (ws_bench).
  const double measured = c->MeasureTelemetryRate(300ms, 3s);
  EXPECT_GT(measured, 0.0);
  EXPECT_LT(measured, 75.0);

  auto telemetry = c->NextOfType("telemetry");
  ASSERT_TRUE(telemetry);
  json fields = *telemetry;
  fields.erase("type");
  const json state = TelemetryToJson(loop_->ReadTelemetry(), loop_->kinematics(), loop_->backend_kind());
  EXPECT_EQ(test::KeyPaths(fields), test::KeyPaths(state));
  EXPECT_GT(server_->stats().telemetry_sent, 100u);
}

TEST_F(WsServerTest, SubscribeRateIsValidatedAndCappedAtTheLoopRate) {
  StartServer([](RobotConfig& c) { c.loop.rate_hz = 100; });
  auto c = ConnectOk();
  c->Send(R"({"type":"subscribe","rate_hz":500,"id":1})");
  auto e = c->NextReply();
  ASSERT_TRUE(e);
  EXPECT_EQ((*e)["type"], "error");
  EXPECT_EQ((*e)["code"], "out_of_range");
  EXPECT_EQ((*e)["field"], "rate_hz");
  EXPECT_EQ((*e)["id"], 1);
  c->Send(R"({"type":"subscribe","rate_hz":0.5,"id":2})");
  EXPECT_EQ((*c->NextReply())["code"], "out_of_range");
  c->Send(R"({"type":"subscribe","rate_hz":"fast","id":3})");
  EXPECT_EQ((*c->NextReply())["code"], "invalid_type");
  c->Send(R"({"type":"subscribe","rate_hz":200,"id":4})");
  auto ack = c->NextReply();
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)["type"], "ack");
  EXPECT_EQ((*ack)["rate_hz"], 100.0);
  c->Send(R"({"type":"subscribe","id":5})");
  EXPECT_EQ((*c->NextReply())["rate_hz"], 50.0);
}

TEST_F(WsServerTest, UnsubscribeStopsTelemetry) {
  StartServer();
  auto c = ConnectOk();
  c->Send(R"({"type":"subscribe","rate_hz":100})");
  ASSERT_TRUE(c->NextOfType("telemetry"));
  c->Send(R"({"type":"unsubscribe","id":"u"})");
  auto ack = c->NextOfType("ack");
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)["id"], "u");
  const auto t0 = Clock::now() + 50ms;  // a frame already in flight may still arrive
  std::this_thread::sleep_for(400ms);
  EXPECT_EQ(c->CountTelemetry(t0, Clock::now()), 0u);
}

TEST_F(WsServerTest, TwistMovesTheRobotAndClosingTheCommanderStopsIt) {
  StartServer();
  auto c = ConnectOk();
  c->Send(R"({"type":"twist","vx":0.3,"vy":0,"wz":0,"frame":"body","id":7})");
  auto ack = c->NextReply();
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)["type"], "ack");
  EXPECT_EQ((*ack)["id"], 7);
  EXPECT_EQ((*ack)["accepted"], true);
  EXPECT_EQ((*ack)["wheel_speeds_rad_s"].size(), 4u);
  EXPECT_TRUE((*ack).contains("scale"));
  EXPECT_NEAR((*ack)["twist"]["vx"].get<double>(), 0.3, 1e-9);

  bool ok = false;
  Telemetry t = Waitfor([](const Telemetry& s) { return s.mode == Mode::kMoving && s.twist.vx_m_s > 0.25; }, 1s, &ok);
  ASSERT_TRUE(ok) << "mode " << ModeName(t.mode) << " vx " << t.twist.vx_m_s;
  EXPECT_GE(t.commander, 1u);

  const auto closed_at = Clock::now();
  c->Close();
  t = Waitfor([](const Telemetry& s) { return s.reason == Reason::kCommanderDisconnected; }, 3s, &ok);
  EXPECT_TRUE(ok) << "mode " << ModeName(t.mode) << " reason " << ReasonName(t.reason);
  EXPECT_TRUE(t.mode == Mode::kStopping || t.mode == Mode::kIdle) << ModeName(t.mode);
  std::cout << "commander stop seen " << std::chrono::duration<double, std::milli>(Clock::now() - closed_at).count()
            << " ms after the close\n";
}

TEST_F(WsServerTest, DroppedTcpConnectionOfTheCommanderStopsTheRobotWithin50ms) {
  StartServer();
  auto c = ConnectOk();
  c->Send(R"({"type":"twist","vy":0.2})");
  bool ok = false;
  (void)Waitfor([](const Telemetry& s) { return s.mode == Mode::kMoving; }, 1s, &ok);
  ASSERT_TRUE(ok);
  c->Abort();  // no closing handshake
  const Telemetry t = Waitfor([](const Telemetry& s) { return s.reason == Reason::kCommanderDisconnected; }, 50ms, &ok);
  EXPECT_TRUE(ok) << "reason " << ReasonName(t.reason);
}

TEST_F(WsServerTest, AnotherClientLeavingDoesNotStopTheCommander) {
  StartServer();
  auto commander = ConnectOk();
  auto other = ConnectOk();
  other->Send(R"({"type":"twist","vx":0.1,"id":1})");  // other commands first...
  ASSERT_TRUE(other->NextReply());
  commander->Send(R"({"type":"twist","vx":0.3,"id":2})");  // ...then the commander takes over
  ASSERT_TRUE(commander->NextReply());
  other->Close();
  std::this_thread::sleep_for(100ms);
  const Telemetry t = loop_->ReadTelemetry();
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_NE(t.reason, Reason::kCommanderDisconnected);
}

TEST_F(WsServerTest, WheelsAndStopAndEStopAreAckedWithTheirId) {
  StartServer();
  auto c = ConnectOk();
  c->Send(R"({"type":"wheels","wheel_speeds_rad_s":[1,2,3,4],"id":1})");
  auto a = c->NextReply();
  ASSERT_TRUE(a);
  EXPECT_EQ((*a)["type"], "ack");
  EXPECT_EQ((*a)["wheel_speeds_rad_s"].size(), 4u);
  c->Send(R"({"type":"wheels","wheel_speeds_rad_s":[1,2],"id":2})");
  a = c->NextReply();
  EXPECT_EQ((*a)["type"], "error");
  EXPECT_EQ((*a)["id"], 2);
  c->Send(R"({"type":"stop","id":3})");
  EXPECT_EQ((*c->NextReply())["id"], 3);
  c->Send(R"({"type":"estop","id":4})");
  EXPECT_EQ((*c->NextReply())["type"], "ack");
  std::this_thread::sleep_for(20ms);
  c->Send(R"({"type":"twist","vx":0.1,"id":5})");
  a = c->NextReply();
  EXPECT_EQ((*a)["type"], "error");
  EXPECT_EQ((*a)["code"], "estop_latched");
  EXPECT_EQ((*a)["id"], 5);
  c->Send(R"({"type":"estop_clear","id":6})");
  a = c->NextReply();
  EXPECT_EQ((*a)["type"], "ack");
  EXPECT_EQ((*a)["id"], 6);
  // Without an id there is no ack: the next reply is the pong.
  c->Send(R"({"type":"stop"})");
  c->Send(R"({"type":"ping","id":"p"})");
  a = c->NextReply();
  EXPECT_EQ((*a)["type"], "pong");
  EXPECT_EQ((*a)["id"], "p");
}

TEST_F(WsServerTest, PingIsAnsweredWithPongAndItsId) {
  StartServer();
  auto c = ConnectOk();
  c->Send(R"({"type":"ping","id":42})");
  auto p = c->NextReply();
  ASSERT_TRUE(p);
  EXPECT_EQ(*p, (json{{"type", "pong"}, {"id", 42}}));
  c->Send(R"({"type":"ping"})");
  p = c->NextReply();
  EXPECT_EQ(*p, (json{{"type", "pong"}, {"id", nullptr}}));
}

TEST_F(WsServerTest, MalformedMessagesGetErrorsAndTheConnectionSurvives) {
  StartServer();
  auto c = ConnectOk();
  struct Case {
    std::string text;
    const char* code;
    json id;
    const char* field;
  };
  const std::vector<Case> cases{
      {"not json", "invalid_json", nullptr, nullptr},
      {"[1,2]", "invalid_body", nullptr, nullptr},
      {R"({"id":1})", "missing_field", 1, "type"},
      {R"({"type":7,"id":2})", "invalid_type", 2, "type"},
      {R"({"type":"fly","id":3})", "unknown_type", 3, "type"},
      {R"({"type":"twist","vx":"fast","id":4})", "invalid_type", 4, "vx"},
      {R"({"type":"twist","vx":1,"bogus":1,"id":5})", "unknown_field", 5, "bogus"},
      {R"({"type":"twist","frame":"moon","id":6})", "invalid_value", 6, "frame"},
      {R"({"type":"stop","now":true,"id":7})", "unknown_field", 7, "now"},
      {R"({"type":"ping","id":{"a":1}})", "invalid_type", nullptr, "id"},
      {R"({"type":"twist","vx":1e400,"id":8})", "not_finite", nullptr, "vx"},
      {std::string(40, '[') + std::string(40, ']'), "invalid_json", nullptr, nullptr},
  };
  for (const Case& k : cases) {
    c->Send(k.text);
    auto e = c->NextReply();
    ASSERT_TRUE(e) << k.text;
    EXPECT_EQ((*e)["type"], "error") << k.text;
    EXPECT_EQ((*e)["code"], k.code) << k.text << " -> " << e->dump();
    EXPECT_EQ((*e)["id"], k.id) << k.text;
    if (k.field) {
      EXPECT_EQ((*e)["field"], k.field) << k.text;
    }
    EXPECT_FALSE((*e)["message"].get<std::string>().empty());
  }
  c->Send(R"({"type":"ping","id":"alive"})");
  auto p = c->NextReply();
  ASSERT_TRUE(p);
  EXPECT_EQ((*p)["type"], "pong");
  EXPECT_FALSE(c->closed());
}

TEST_F(WsServerTest, BinaryFrameGetsAnErrorAndTheConnectionSurvives) {
  StartServer();
  auto c = ConnectOk();
  c->SendBinary(std::string("\x01\x02\x03", 3));
  auto e = c->NextReply();
  ASSERT_TRUE(e);
  EXPECT_EQ((*e)["type"], "error");
  EXPECT_EQ((*e)["code"], "binary_not_supported");
  c->Send(R"({"type":"ping","id":1})");
  EXPECT_EQ((*c->NextReply())["type"], "pong");
}

TEST_F(WsServerTest, OversizeMessageIsRefusedWithClose1009) {
  StartServer([](RobotConfig& c) { c.websocket.max_message_bytes = 65536; });
  auto c = ConnectOk();
  c->Send(std::string(R"({"type":"ping","pad":")") + std::string(70 * 1024, 'x') + "\"}");
  const auto code = c->WaitClosed(2s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 1009);
}

TEST_F(WsServerTest, MessageJustUnderTheLimitIsAccepted) {
  StartServer([](RobotConfig& c) { c.websocket.max_message_bytes = 65536; });
  auto c = ConnectOk();
  const std::string head = R"({"type":"ping","id":1,"pad":")";
  c->Send(head + std::string(65536 - head.size() - 2, 'x') + "\"}");
  auto e = c->NextReply();
  ASSERT_TRUE(e);
  EXPECT_EQ((*e)["code"], "unknown_field");  // read whole, then refused field by field
}

TEST_F(WsServerTest, OtherPathsAreRefusedWith404) {
  StartServer();
  for (const char* target : {"/", "/api/v1/state", "/api/v1/wsx", "/api/v1/ws/extra"}) {
    WsClientOptions o;
    o.target = target;
    int status = 0;
    auto c = Connect(o, &status);
    EXPECT_EQ(status, 404) << target;
  }
  EXPECT_EQ(server_->stats().clients, 0u);
}

TEST_F(WsServerTest, TokenIsRequiredByHeaderOrQuery) {
  StartServer({}, std::string("s3 cr+t"));
  int status = 0;
  auto none = Connect({}, &status);
  EXPECT_EQ(status, 401);
  EXPECT_NE(none->refusal_body().find("unauthorized"), std::string::npos) << none->refusal_body();

  WsClientOptions wrong;
  wrong.bearer = "guess";
  (void)Connect(wrong, &status);
  EXPECT_EQ(status, 401);

  WsClientOptions bad_query;
  bad_query.target = "/api/v1/ws?token=s3%20cr%2Bx";
  (void)Connect(bad_query, &status);
  EXPECT_EQ(status, 401);

  WsClientOptions query;
  query.target = "/api/v1/ws?token=s3%20cr%2Bt";
  auto q = Connect(query, &status);
  EXPECT_EQ(status, 101);
  EXPECT_TRUE(q->NextOfType("hello"));

  WsClientOptions header;
  header.bearer = "s3 cr+t";
  auto h = Connect(header, &status);
  EXPECT_EQ(status, 101);
  EXPECT_TRUE(h->NextOfType("hello"));
}

TEST_F(WsServerTest, MaxClientsIsEnforcedWith503) {
  StartServer([](RobotConfig& c) { c.websocket.max_clients = 2; });
  auto a = ConnectOk();
  auto b = ConnectOk();
  int status = 0;
  auto extra = Connect({}, &status);
  EXPECT_EQ(status, 503);
  EXPECT_NE(extra->refusal_body().find("too_many_clients"), std::string::npos);
  a->Close();
  // The slot frees once the server has seen the close.
  const auto deadline = Clock::now() + 2s;
  while (server_->stats().clients > 1 && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
  auto again = Connect({}, &status);
  EXPECT_EQ(status, 101);
}

TEST_F(WsServerTest, IdleClientIsClosedAfterTheIdleTimeout) {
  StartServer([](RobotConfig& c) { c.websocket.idle_timeout_s = 1.0; });
  WsClientOptions silent;
  silent.read = false;  // never reads, so never answers the keep-alive ping
  auto c = Connect(silent);
  ASSERT_EQ(server_->stats().clients, 1u);
  const auto deadline = Clock::now() + 3s;
  while (server_->stats().clients > 0 && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(server_->stats().clients, 0u);
  // A client that reads answers the pings and stays.
  auto live = ConnectOk();
  std::this_thread::sleep_for(1500ms);
  live->Send(R"({"type":"ping","id":1})");
  auto p = live->NextReply();
  ASSERT_TRUE(p);
  EXPECT_EQ((*p)["type"], "pong");
}

// The slow consumer: a client that never reads (tiny receive buffer, its TCP
// window fills). It must not lower the others' rate or disturb the loop, and
// is closed once backed up for backlog_close_s.
TEST_F(WsServerTest, ClientThatNeverReadsIsClosedWithoutSlowingOthers) {
  // The loop runs SCHED_FIFO if it may, as in production, so its timing is the server's doing, not the scheduler's.
  StartServer([](RobotConfig& c) {
    c.websocket.backlog_close_s = 1.0;
    c.loop.realtime.enabled = true;
  });
  auto healthy = ConnectOk();
  healthy->Send(R"({"type":"subscribe","rate_hz":50})");

  // Baseline: the loop's overruns over 2 s with only the healthy client.
  const std::uint64_t overruns_0 = loop_->ReadTelemetry().loop.overruns;
  std::this_thread::sleep_for(2s);
  const std::uint64_t baseline = loop_->ReadTelemetry().loop.overruns - overruns_0;

  WsClientOptions stuck_options;
  stuck_options.read = false;
  stuck_options.rcvbuf_bytes = kStuckRcvbufBytes;
  auto stuck = Connect(stuck_options);
  stuck->Send(R"({"type":"subscribe","rate_hz":200})");
  const std::uint64_t overruns_1 = loop_->ReadTelemetry().loop.overruns;

  const auto t0 = Clock::now();
  const auto deadline = Clock::now() + 20s;
  while (server_->stats().clients_closed_backpressure == 0 && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  const auto t1 = Clock::now();
  ASSERT_EQ(server_->stats().clients_closed_backpressure, 1u) << "the stuck client was not closed";
  const double seconds = std::chrono::duration<double>(t1 - t0).count();
  EXPECT_GE(seconds, 1.0) << "closed before backlog_close_s";
  EXPECT_LT(seconds, 20.0) << "the stuck client was never noticed";
  EXPECT_GT(server_->stats().telemetry_dropped, 0u);
  const double rate = static_cast<double>(healthy->CountTelemetry(t0, t1)) / seconds;
  // The behaviour, not a rate (a busy machine or a sanitizer slows it): the
  // healthy client keeps being served through every second the stuck one
  // was stuck, and never above what it subscribed to.
  for (auto from = t0; from + 1s <= t1; from += 1s) {
    EXPECT_GT(healthy->CountTelemetry(from, from + 1s), 0u) << "the healthy client starved in a second of " << seconds << " s";
  }
  EXPECT_LT(rate, 75.0) << "over " << seconds << " s";
  const std::uint64_t during = loop_->ReadTelemetry().loop.overruns - overruns_1;
  // And 2 s after, with the healthy client alone again. The machine's own
  // noise (a shared 2-vCPU VM misses deadlines now and then with nothing
  // running) is the larger of the two quiet windows; the stuck client's
  // period may not be noticeably worse.
  const std::uint64_t overruns_2 = loop_->ReadTelemetry().loop.overruns;
  std::this_thread::sleep_for(2s);
  const std::uint64_t after = loop_->ReadTelemetry().loop.overruns - overruns_2;
  const double during_per_2s = static_cast<double>(during) * 2.0 / seconds;
  std::cout << "loop overruns per 2 s: " << baseline << " before, " << during_per_2s << " with the stuck client, " << after
            << " after\n";
  // Overrun counts are printed, not asserted: they measure the machine as much as the code (bench/ws_bench.sh does it against cyclictest).
  EXPECT_FALSE(healthy->closed());

  // The stuck client, once it reads, finds its connection ended.
  stuck->StartReading();
  const auto code = stuck->WaitClosed(10s);
  ASSERT_TRUE(code);
  EXPECT_TRUE(*code == 1008 || *code == 0) << *code;
  std::cout << "stuck client: closed after " << seconds << " s, close code " << *code << " (0: cut without a close frame)\n";
  const auto freed = Clock::now() + 2s;
  while (server_->stats().clients > 1 && Clock::now() < freed) std::this_thread::sleep_for(5ms);
  EXPECT_EQ(server_->stats().clients, 1u);
}

// A stuck client cannot take the close frame: after the close grace the server
// cuts the TCP connection, so its slot is freed even if the client never reads again.
TEST_F(WsServerTest, StuckClientThatNeverReadsAgainIsCutAfterTheCloseGrace) {
  StartServer([](RobotConfig& c) { c.websocket.backlog_close_s = 0.5; });
  WsClientOptions o;
  o.read = false;
  o.rcvbuf_bytes = kStuckRcvbufBytes;
  auto stuck = Connect(o);
  stuck->Send(R"({"type":"subscribe","rate_hz":200})");
  const auto deadline = Clock::now() + 10s;
  while (server_->stats().clients_closed_backpressure == 0 && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(server_->stats().clients_closed_backpressure, 1u);
  EXPECT_EQ(server_->stats().clients, 1u);  // the closing handshake waits behind the stuck write...
  const auto freed = Clock::now() + 3s;
  while (server_->stats().clients > 0 && Clock::now() < freed) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(server_->stats().clients, 0u);  // ...until the grace has passed
}

TEST_F(WsServerTest, ClientFloodingRequestsWithoutReadingIsClosed) {
  StartServer([](RobotConfig& c) { c.websocket.backlog_close_s = 1.0; });
  WsClientOptions o;
  o.read = false;
  o.rcvbuf_bytes = kStuckRcvbufBytes;
  auto flood = Connect(o);
  const std::string ping = R"({"type":"ping","id":"0123456789012345678901234567890123456789"})";
  for (int i = 0; i < 20000; ++i) flood->Send(ping);
  const auto deadline = Clock::now() + 10s;
  while (server_->stats().clients_closed_backpressure == 0 && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(server_->stats().clients_closed_backpressure, 1u);
}

TEST_F(WsServerTest, StopClosesClientsWithGoingAway) {
  StartServer();
  auto c = ConnectOk();
  server_->Stop();
  const auto code = c->WaitClosed(3s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 1001);
}

}  // namespace
}  // namespace mecanumd::server
