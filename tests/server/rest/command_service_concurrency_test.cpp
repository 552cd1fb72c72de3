// The command path under concurrent use, as the server runs it: the loop
// thread (RunThread) and several HTTP-worker-like threads calling one
// CommandService and ConfigStore at once (twist, wheels, stop, e-stop and its
// clear, odometry reset, live-limit patches), while readers take telemetry and
// the config JSON. Built and run under ThreadSanitizer by the tsan preset
// (label "tsan"); its assertions hold in every build.

#include "core/config/config_json.hpp"
#include "core/drive/drive_factory.hpp"
#include "core/loop/control_loop.hpp"
#include "server/command_service.hpp"
#include "server/config_store.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

namespace mecanumd::server_test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using server::ApiError;

RobotConfig Config() {
  RobotConfig c = LoadConfigFile(std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json");
  c.loop.realtime.enabled = false;  // normal priority: the test shares the machine
  return c;
}

// Each status a refused request may carry here: 400 never (the bodies are
// valid), 409 while e-stopped, 503 when the queue is momentarily full.
bool ExpectedRefusal(const ApiError& e) { return e.status == 409 || e.status == 503; }

TEST(CommandServiceConcurrency, WritersReadersAndTheLoopThreadTogetherStayConsistent) {
  const RobotConfig config = Config();
  ControlLoop loop(config, MakeDrive(config));
  loop.Start();
  (void)loop.RunThread();
  server::ConfigStore store(config);
  server::CommandService commands(loop, store);

  std::atomic<bool> stop{false};
  std::atomic<int> unexpected{0};
  std::atomic<long> accepted{0};
  std::vector<std::string> errors(6);
  auto note = [&](std::size_t who, const ApiError& e) {
    if (!ExpectedRefusal(e)) {
      unexpected.fetch_add(1);
      errors[who] = std::to_string(e.status) + " " + e.code + ": " + e.message;
    }
  };

  std::vector<std::thread> threads;
  // Two drivers: twists and wheel speeds from different sources.
  for (std::size_t w = 0; w < 2; ++w) {
    threads.emplace_back([&, w] {
      int i = 0;
      while (!stop.load()) {
        const double v = 0.1 * ((i++ % 7) - 3);
        auto r = w == 0 ? commands.Twist(json{{"vx", v}, {"wz", -v}}, 1)
                        : commands.Wheels(json{{"wheel_speeds_rad_s", {v, -v, v, -v}}}, 2);
        if (auto* e = std::get_if<ApiError>(&r)) note(w, *e);
        else accepted.fetch_add(1);
        std::this_thread::sleep_for(200us);
      }
    });
  }
  // E-stop, clear and stop from a third source.
  threads.emplace_back([&] {
    int i = 0;
    while (!stop.load()) {
      switch (i++ % 4) {
        case 0: (void)commands.EStop(3); break;
        case 1: (void)commands.EStopClear(3); break;
        case 2: if (auto r = commands.Stop(3); std::holds_alternative<ApiError>(r)) note(2, std::get<ApiError>(r)); break;
        default: if (auto r = commands.OdometryReset(nullptr, 3); std::holds_alternative<ApiError>(r)) note(2, std::get<ApiError>(r));
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  // Live-limit patches between two valid values.
  threads.emplace_back([&] {
    int i = 0;
    while (!stop.load()) {
      const double watchdog_s = (i++ % 2) == 0 ? 0.3 : 0.5;
      auto r = store.Patch(json{{"limits", {{"watchdog_s", watchdog_s}}}}, loop);
      if (auto* e = std::get_if<ApiError>(&r); e && e->status != 503) note(3, *e);
      std::this_thread::sleep_for(2ms);
    }
  });
  // Readers: telemetry and the config, as GET /state and GET /config do.
  std::atomic<long> reads{0};
  for (int r = 0; r < 2; ++r) {
    threads.emplace_back([&] {
      while (!stop.load()) {
        const Telemetry t = loop.ReadTelemetry();
        if (!std::isfinite(t.saturation_scale) || t.saturation_scale < 0.0 || t.saturation_scale > 1.0) unexpected.fetch_add(1);
        const json c = store.ConfigJson();
        const double w = c.at("limits").at("watchdog_s").get<double>();
        if (w != 0.3 && w != 0.5 && w != config.limits.watchdog_s) unexpected.fetch_add(1);
        reads.fetch_add(1);
        std::this_thread::sleep_for(500us);
      }
    });
  }

  std::this_thread::sleep_for(1500ms);
  stop.store(true);
  for (auto& t : threads) t.join();
  for (const auto& e : errors) EXPECT_TRUE(e.empty()) << e;
  EXPECT_EQ(unexpected.load(), 0);
  EXPECT_GT(accepted.load(), 0);
  EXPECT_GT(reads.load(), 0);

  // Afterwards the path still works: an e-stop latches and refuses motion, a
  // clear lets a command through, and the loop follows it.
  ASSERT_TRUE(std::holds_alternative<server::Ok>(commands.EStop(3)));
  auto refused = commands.Twist(json{{"vx", 0.2}}, 1);
  ASSERT_TRUE(std::holds_alternative<ApiError>(refused));
  EXPECT_EQ(std::get<ApiError>(refused).status, 409);
  ASSERT_TRUE(std::holds_alternative<server::Ok>(commands.EStopClear(3)));
  bool moving = false;
  for (int i = 0; i < 200 && !moving; ++i) {
    (void)commands.Twist(json{{"vx", 0.2}}, 1);
    std::this_thread::sleep_for(10ms);
    moving = loop.ReadTelemetry().twist.vx_m_s > 0.05;
  }
  EXPECT_TRUE(moving);
  EXPECT_TRUE(loop.Shutdown());
}

}  // namespace
}  // namespace mecanumd::server_test
