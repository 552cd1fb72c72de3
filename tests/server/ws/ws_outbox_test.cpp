// The per-client send policy and the upgrade checks, without any socket.
#include "server/ws/ws_outbox.hpp"
#include "server/ws/ws_upgrade.hpp"

#include <gtest/gtest.h>

#include <chrono>

namespace mecanumd::server::ws {
namespace {

Frame F(std::string s) { return std::make_shared<const std::string>(std::move(s)); }

TEST(Outbox, RepliesLeaveInOrderBeforeTelemetry) {
  Outbox box;
  EXPECT_FALSE(box.PushTelemetry(F("t1")));
  ASSERT_EQ(box.PushReply(F("a")), Outbox::Push::kQueued);
  ASSERT_EQ(box.PushReply(F("b")), Outbox::Push::kQueued);
  EXPECT_EQ(*box.Pop(), "a");
  EXPECT_FALSE(box.last_pop_was_telemetry());
  EXPECT_EQ(*box.Pop(), "b");
  EXPECT_EQ(*box.Pop(), "t1");
  EXPECT_TRUE(box.last_pop_was_telemetry());
  EXPECT_EQ(box.Pop(), nullptr);
  EXPECT_TRUE(box.empty());
}

TEST(Outbox, TelemetryIsNewestWinsAndCountsTheReplacedFrameAsDropped) {
  Outbox box;
  EXPECT_FALSE(box.PushTelemetry(F("t1")));
  EXPECT_TRUE(box.PushTelemetry(F("t2")));
  EXPECT_TRUE(box.PushTelemetry(F("t3")));
  EXPECT_EQ(box.queued_bytes(), 2u);
  EXPECT_EQ(*box.Pop(), "t3");
  EXPECT_TRUE(box.empty());
}

TEST(Outbox, RepliesAreBoundedByCountAndBytes) {
  Outbox box;
  for (std::size_t i = 0; i < kMaxQueuedReplies; ++i) ASSERT_EQ(box.PushReply(F("x")), Outbox::Push::kQueued);
  EXPECT_EQ(box.PushReply(F("x")), Outbox::Push::kOverflow);

  Outbox big;
  const std::string half(kMaxQueuedReplyBytes / 2, 'y');
  EXPECT_EQ(big.PushReply(F(half)), Outbox::Push::kQueued);
  EXPECT_EQ(big.PushReply(F(half)), Outbox::Push::kQueued);
  EXPECT_EQ(big.PushReply(F("z")), Outbox::Push::kOverflow);
  EXPECT_LE(big.queued_bytes(), kMaxQueuedReplyBytes);
}

int CountTakes(double rate_hz, double tick_hz, double seconds, double jitter_s = 0.0) {
  RateSchedule s;
  s.Start(rate_hz);
  const auto t0 = RateSchedule::Clock::time_point{} + std::chrono::hours(1);
  int taken = 0;
  const int ticks = static_cast<int>(seconds * tick_hz);
  for (int i = 0; i < ticks; ++i) {
    const double jitter = (i % 2 == 0 ? 1 : -1) * jitter_s;
    const auto t = t0 + std::chrono::duration_cast<RateSchedule::Clock::duration>(std::chrono::duration<double>(i / tick_hz + jitter));
    taken += s.Take(t) ? 1 : 0;
  }
  return taken;
}

TEST(RateSchedule, TakesEveryTickWhenItsRateIsTheTickRate) { EXPECT_EQ(CountTakes(50, 50, 10), 500); }

TEST(RateSchedule, AveragesItsOwnRateUnderAFasterTick) {
  EXPECT_EQ(CountTakes(50, 200, 10), 500);
  EXPECT_NEAR(CountTakes(30, 200, 10), 300, 1);
  EXPECT_NEAR(CountTakes(1, 200, 10), 10, 1);
  EXPECT_NEAR(CountTakes(199, 200, 10), 1990, 2);
}

TEST(RateSchedule, TimerJitterDoesNotCostFrames) {
  // +-2 ms of jitter on a 20 ms tick: still one frame per tick.
  EXPECT_EQ(CountTakes(50, 50, 10, 0.002), 500);
}

TEST(RateSchedule, StoppedTakesNothing) {
  RateSchedule s;
  EXPECT_FALSE(s.Take(RateSchedule::Clock::now()));
  s.Start(10);
  s.Stop();
  EXPECT_FALSE(s.Take(RateSchedule::Clock::now()));
}

TEST(Upgrade, ParsesPathAndPercentDecodedToken) {
  const UpgradeTarget t = ParseTarget("/api/v1/ws?x=1&token=a%20b%2Bc&y");
  EXPECT_EQ(t.path, "/api/v1/ws");
  ASSERT_TRUE(t.token);
  EXPECT_EQ(*t.token, "a b+c");
  EXPECT_FALSE(ParseTarget("/api/v1/ws").token);
  EXPECT_EQ(ParseTarget("/api/v1/ws?tokens=1").token, std::nullopt);
}

TEST(Upgrade, ChecksPathThenUpgradeThenToken) {
  const std::optional<std::string> token = "s3";
  const auto status = [&](UpgradeRequest r, const std::optional<std::string>& t) {
    const auto refused = CheckUpgrade(r, t, nullptr);
    return refused ? refused->status : 0;
  };
  EXPECT_EQ(status({"/other", "", {}, {}, true}, token), 404);
  EXPECT_EQ(status({"/api/v1/ws", "", {}, {}, false}, token), 426);
  EXPECT_EQ(status({"/api/v1/ws", "", {}, {}, true}, token), 401);
  EXPECT_EQ(status({"/api/v1/ws?token=no", "", {}, {}, true}, token), 401);
  EXPECT_EQ(status({"/api/v1/ws?token=s3", "", {}, {}, true}, token), 0);
  EXPECT_EQ(status({"/api/v1/ws", "Bearer s3", {}, {}, true}, token), 0);
  EXPECT_EQ(status({"/api/v1/ws", "Bearer s3x", {}, {}, true}, token), 401);
  EXPECT_EQ(status({"/api/v1/ws", "", {}, {}, true}, std::nullopt), 0);
}

TEST(Upgrade, ChecksHostAndOriginBeforeTheToken) {
  EdgePolicySettings s;
  s.machine_names = {"robot"};
  s.http_port = 8080;
  const EdgePolicy edge(s);
  const std::optional<std::string> token = "s3";
  const auto refused = [&](std::optional<std::string_view> host, std::optional<std::string_view> origin) {
    return CheckUpgrade({"/api/v1/ws", "Bearer s3", host, origin, true}, token, &edge);
  };
  EXPECT_FALSE(refused("127.0.0.1:8081", std::nullopt));
  EXPECT_FALSE(refused("robot:8081", "http://robot:8080"));
  EXPECT_FALSE(refused("localhost:8081", "http://localhost:8080"));
  ASSERT_TRUE(refused("attacker.example:8081", std::nullopt));
  EXPECT_EQ(refused("attacker.example:8081", std::nullopt)->status, 421);
  ASSERT_TRUE(refused("127.0.0.1:8081", "http://attacker.example"));
  EXPECT_EQ(refused("127.0.0.1:8081", "http://attacker.example")->status, 403);
  EXPECT_EQ(refused("127.0.0.1:8081", "http://attacker.example")->code, "origin_not_allowed");
  // The refusal comes before the token: a page cannot probe tokens.
  EXPECT_EQ(CheckUpgrade({"/api/v1/ws", "", "127.0.0.1", "http://attacker.example", true}, token, &edge)->status, 403);
}

}  // namespace
}  // namespace mecanumd::server::ws
