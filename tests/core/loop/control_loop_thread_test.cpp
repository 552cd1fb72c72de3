// The control loop in real-time mode (RunThread) and under concurrent use:
// many writer threads submitting commands, readers reading telemetry, one
// event consumer. Built and run under ThreadSanitizer by the tsan preset.

#include "core/drive/sim_drive.hpp"
#include "loop_test_support.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

namespace mecanumd {
namespace {

using namespace std::chrono_literals;
using testing::MakeLoopOnSim;
using testing::PaperConfig;
using testing::SimpleCommand;
using testing::TwistCommand;

bool SanitizerBuild() {
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
  return true;
#else
  return false;
#endif
}

TEST(ControlLoopThread, RunsAtTheConfiguredRateAndFollowsATwist) {
  RobotConfig config = PaperConfig();
  auto made = MakeLoopOnSim(config);
  ControlLoop& loop = *made.loop;
  loop.Start();
  const RealtimeReport report = loop.RunThread();
  if (!report.sched_fifo) {
    EXPECT_FALSE(report.warning.empty());
    EXPECT_NE(report.warning.find("CAP_SYS_NICE"), std::string::npos) << report.warning;
  } else {
    EXPECT_TRUE(report.warning.empty()) << report.warning;
  }
  EXPECT_TRUE(loop.running());

  const auto start = std::chrono::steady_clock::now();
  Telemetry t = loop.ReadTelemetry();
  while (std::chrono::steady_clock::now() - start < 600ms) {
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.5, 0.0, 0.0)));
    std::this_thread::sleep_for(50ms);
    t = loop.ReadTelemetry();
  }
  EXPECT_EQ(t.loop.realtime, report.sched_fifo);
  EXPECT_EQ(t.mode, Mode::kMoving);
  EXPECT_NEAR(t.wheels[0].command_rad_s, 10.0, 1e-9);
  EXPECT_NEAR(t.measured_twist.vx_m_s, 0.5, 0.01);
  // About 600 cycles in 600 ms (generous bounds: CI machines and sanitizers).
  EXPECT_GT(t.seq, SanitizerBuild() ? 100U : 400U);
  EXPECT_LT(t.seq, 700U);
  EXPECT_NEAR(t.time_s, static_cast<double>(t.seq) * 1e-3, 0.05 + static_cast<double>(t.loop.overruns) * 1e-3);
  EXPECT_GT(t.pose.x_m, 0.1);
  EXPECT_GE(t.loop.latency_total.max_us, t.loop.latency_total.p99_us);
  EXPECT_GE(t.loop.latency_total.p99_us, t.loop.latency_total.p50_us);

  EXPECT_TRUE(loop.Shutdown());
  EXPECT_FALSE(loop.running());
  EXPECT_FALSE(made.drive->active());
  const Telemetry last = loop.ReadTelemetry();
  EXPECT_EQ(last.reason, Reason::kShutdown);
  for (std::size_t i = 0; i < last.wheel_count; ++i) EXPECT_EQ(last.wheels[i].command_rad_s, 0.0);
}

// The simulated drive whose Read can be held (test side), as if the loop
// thread were stopped (SIGSTOP, a stalled bus, starvation): the loop takes
// no command until it is released.
class StallableDrive final : public Drive {
 public:
  StallableDrive(const SimDriveSettings& settings, std::size_t wheels) : inner_(settings, wheels) {}
  [[nodiscard]] std::string_view kind() const override { return "sim"; }
  void Configure() override { inner_.Configure(); }
  void Activate() override { inner_.Activate(); }
  void BeginActivate() override { inner_.BeginActivate(); }
  [[nodiscard]] DriveLifecycle lifecycle() const override { return inner_.lifecycle(); }
  DriveStatus Write(const WheelVector& command_rad_s, double time_s, double period_s) override {
    for (Eigen::Index i = 0; i < command_rad_s.size(); ++i) {
      if (command_rad_s[i] != 0.0) moved.store(true);
    }
    return inner_.Write(command_rad_s, time_s, period_s);
  }
  DriveStatus Read(DriveFeedback& feedback, double time_s, double period_s) override {
    while (hold.load()) {
      held.store(true);
      std::this_thread::sleep_for(1ms);  // test double: the "stalled" loop
    }
    return inner_.Read(feedback, time_s, period_s);
  }
  bool ClearFaults() override { return inner_.ClearFaults(); }
  bool Deactivate(std::chrono::milliseconds timeout) override { return inner_.Deactivate(timeout); }
  std::atomic<bool> hold{false};
  std::atomic<bool> held{false};
  std::atomic<bool> moved{false};

 private:
  SimDrive inner_;
};

// A twist submitted while the loop is stalled counts its watchdog time from
// its submission: stalled past the watchdog (0.5 s), it is refused, never
// obeyed; stalled briefly, it is obeyed.
TEST(ControlLoopThread, ACommandStaleByTheTimeTheLoopTakesItIsNotObeyed) {
  for (const auto stall : {900ms, 100ms}) {
    const RobotConfig config = PaperConfig();
    auto drive = std::make_unique<StallableDrive>(config.drive.sim, config.wheels.size());
    StallableDrive* d = drive.get();
    ControlLoop loop(config, std::move(drive));
    loop.Start();
    (void)loop.RunThread();
    d->hold.store(true);
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (!d->held.load() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
    ASSERT_TRUE(d->held.load());
    const std::uint64_t rejected_before = loop.ReadTelemetry().rejected_commands;
    ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.5, 0.0, 0.0)));
    std::this_thread::sleep_for(stall);
    d->hold.store(false);
    std::this_thread::sleep_for(100ms);
    const Telemetry t = loop.ReadTelemetry();
    if (stall > config.limits.watchdog_s * 1s) {
      EXPECT_FALSE(d->moved.load()) << "a twist stale on arrival moved the wheels";
      EXPECT_EQ(t.rejected_commands, rejected_before + 1);
      EXPECT_NE(t.mode, Mode::kMoving);
    } else {
      EXPECT_TRUE(d->moved.load()) << "a fresh twist was not obeyed";
      EXPECT_EQ(t.mode, Mode::kMoving);
      EXPECT_EQ(t.rejected_commands, rejected_before);
      // Its age counts from the submission, stall included.
      EXPECT_GE(t.command_age_s, 0.1 + 0.05);
    }
    EXPECT_TRUE(loop.Shutdown());
  }
}

TEST(ControlLoopThread, ShutdownWithoutRunningOnlyStopsTheDrive) {
  auto made = MakeLoopOnSim(PaperConfig());
  EXPECT_TRUE(made.loop->Shutdown());
  EXPECT_FALSE(made.loop->running());
}

TEST(ControlLoopThread, DestructorShutsARunningLoopDown) {
  auto made = MakeLoopOnSim(PaperConfig());
  made.loop->Start();
  (void)made.loop->RunThread();
  std::this_thread::sleep_for(20ms);
  made.loop.reset();  // must not hang or crash
  SUCCEED();
}

// Four writers submit a mix of commands (motion from distinct sources, stop,
// e-stop and clear, limits, odometry resets) while the loop runs at 1 kHz,
// two readers check every snapshot they get, and one thread drains events.
// Each snapshot must be whole: seq never goes back, wheel_count is 4, the
// applied twist is the FK of the wheel commands in the same snapshot, and
// mode/command fields agree. Run under TSan by the tsan preset.
TEST(ControlLoopThread, ConcurrentWritersReadersAndEventConsumerSeeConsistentSnapshots) {
  RobotConfig config = PaperConfig();
  auto made = MakeLoopOnSim(config);
  ControlLoop& loop = *made.loop;
  loop.Start();
  (void)loop.RunThread();
  const LiveLimits limits = LiveLimitsFromConfig(config);

  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> accepted{0};
  std::atomic<std::uint64_t> refused{0};
  std::vector<std::thread> writers;
  for (int w = 0; w < 4; ++w) {
    writers.emplace_back([&, w] {
      std::uint64_t n = 0;
      while (!stop.load(std::memory_order_relaxed)) {
        Command c;
        switch ((n + static_cast<std::uint64_t>(w)) % 10) {
          case 0: c = SimpleCommand(CommandKind::kStop); break;
          case 1: c = SimpleCommand(w == 0 ? CommandKind::kEStop : CommandKind::kEStopClear); break;
          case 2:
            c = SimpleCommand(CommandKind::kSetLimits);
            c.limits = limits;
            break;
          case 3: c = SimpleCommand(CommandKind::kCommanderLost, static_cast<SourceId>(w + 1)); break;
          case 4:
            c = SimpleCommand(CommandKind::kOdometryReset);
            c.pose = Pose2d{0.1 * w, 0.0, 0.0};
            break;
          default:
            c = TwistCommand(0.1 * (w + 1), 0.05 * static_cast<double>(n % 3), 0.2, w % 2 ? Frame::kWorld : Frame::kBody,
                             static_cast<SourceId>(w + 1));
        }
        if (loop.TrySubmit(c)) {
          accepted.fetch_add(1, std::memory_order_relaxed);
        } else {
          refused.fetch_add(1, std::memory_order_relaxed);
        }
        ++n;
        std::this_thread::sleep_for(std::chrono::microseconds(200 + 50 * w));
      }
    });
  }
  std::atomic<std::uint64_t> snapshots{0};
  std::atomic<std::uint64_t> bad{0};
  std::vector<std::thread> readers;
  for (int r = 0; r < 2; ++r) {
    readers.emplace_back([&] {
      std::uint64_t last_seq = 0;
      while (!stop.load(std::memory_order_relaxed)) {
        const Telemetry t = loop.ReadTelemetry();
        bool ok = t.seq >= last_seq && t.wheel_count == 4 && t.loop.cycles == t.seq;
        WheelVector u(4);
        for (Eigen::Index i = 0; i < 4; ++i) u[i] = t.wheels[static_cast<std::size_t>(i)].command_rad_s;
        const BodyTwist fk = loop.kinematics().Forward(u).twist;
        ok = ok && std::abs(fk.vx_m_s - t.twist.vx_m_s) < 1e-9 && std::abs(fk.vy_m_s - t.twist.vy_m_s) < 1e-9 &&
             std::abs(fk.wz_rad_s - t.twist.wz_rad_s) < 1e-9;
        ok = ok && (t.mode == Mode::kMoving) == (t.command_kind != ActiveCommand::kNone);
        ok = ok && t.estop == (t.mode == Mode::kEStop);
        for (std::size_t i = 4; i < kMaxWheels; ++i) ok = ok && t.wheels[i].command_rad_s == 0.0;
        if (!ok) bad.fetch_add(1, std::memory_order_relaxed);
        last_seq = t.seq;
        snapshots.fetch_add(1, std::memory_order_relaxed);
      }
    });
  }
  std::atomic<std::uint64_t> events{0};
  std::thread consumer([&] {
    while (!stop.load(std::memory_order_relaxed)) {
      while (loop.TryPopEvent()) events.fetch_add(1, std::memory_order_relaxed);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });

  std::this_thread::sleep_for(1500ms);
  stop.store(true);
  for (auto& t : writers) t.join();
  for (auto& t : readers) t.join();
  consumer.join();
  const Telemetry last = loop.ReadTelemetry();
  EXPECT_TRUE(loop.Shutdown());

  EXPECT_EQ(bad.load(), 0U) << "of " << snapshots.load() << " snapshots";
  EXPECT_GT(snapshots.load(), 1000U);
  EXPECT_GT(accepted.load(), 1000U);
  EXPECT_GT(events.load(), 0U);
  EXPECT_GT(last.rejected_commands, 0U);  // motion during the e-stops
  std::printf("snapshots %llu, commands accepted %llu refused %llu, events %llu, cycles %llu\n",
              static_cast<unsigned long long>(snapshots.load()), static_cast<unsigned long long>(accepted.load()),
              static_cast<unsigned long long>(refused.load()), static_cast<unsigned long long>(events.load()),
              static_cast<unsigned long long>(last.seq));
}

}  // namespace
}  // namespace mecanumd
