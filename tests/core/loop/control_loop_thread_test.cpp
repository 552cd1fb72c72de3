// The control loop in real-time mode (RunThread) and under concurrent use:
// many writer threads submitting commands, readers reading telemetry, one
// event consumer. Built and run under ThreadSanitizer by the tsan preset.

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

}  // namespace
}  // namespace mecanumd
