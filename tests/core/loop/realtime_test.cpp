// Real-time setup: what the one warning says when something is refused, and
// that the loop still runs (at normal priority) when SCHED_FIFO fails.

#include "core/loop/realtime.hpp"

#include "loop_test_support.hpp"

#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <thread>

namespace mecanumd {
namespace {

TEST(RealtimeWarning, SaysWhatFailedAndHowToGrantIt) {
  RealtimeSettings settings;
  settings.priority = 80;
  RealtimeOutcome outcome;
  outcome.requested = true;
  outcome.sched_errno = EPERM;
  outcome.mlock_errno = ENOMEM;
  const std::string w = RealtimeWarning(settings, outcome);
  EXPECT_NE(w.find("SCHED_FIFO priority 80 refused (Operation not permitted)"), std::string::npos) << w;
  EXPECT_NE(w.find("mlockall refused (Cannot allocate memory)"), std::string::npos) << w;
  EXPECT_NE(w.find("normal priority"), std::string::npos) << w;
  EXPECT_NE(w.find("run as root"), std::string::npos) << w;
  EXPECT_NE(w.find("CAP_SYS_NICE"), std::string::npos) << w;
  EXPECT_NE(w.find("/etc/security/limits.conf"), std::string::npos) << w;
  EXPECT_NE(w.find("--cap-add SYS_NICE"), std::string::npos) << w;
  EXPECT_NE(w.find("--cpu-rt-runtime"), std::string::npos) << w;
  EXPECT_NE(w.find("--cap-add IPC_LOCK"), std::string::npos) << w;
}

TEST(RealtimeWarning, NamesOnlyTheContainerFlagOfWhatWasRefused) {
  RealtimeSettings settings;
  RealtimeOutcome no_fifo;
  no_fifo.requested = true;
  no_fifo.memory_locked = true;
  no_fifo.sched_errno = EPERM;
  const std::string w1 = RealtimeWarning(settings, no_fifo);
  EXPECT_NE(w1.find("in a container add --cap-add SYS_NICE (and on a cgroup v1 host a real-time budget: --cpu-rt-runtime)."),
            std::string::npos)
      << w1;
  EXPECT_EQ(w1.find("--cap-add IPC_LOCK"), std::string::npos) << w1;

  RealtimeOutcome no_mlock;
  no_mlock.requested = true;
  no_mlock.sched_fifo = true;
  no_mlock.mlock_errno = EPERM;
  const std::string w2 = RealtimeWarning(settings, no_mlock);
  EXPECT_NE(w2.find("in a container add --cap-add IPC_LOCK."), std::string::npos) << w2;
  EXPECT_EQ(w2.find("--cap-add SYS_NICE"), std::string::npos) << w2;
  EXPECT_EQ(w2.find("--cpu-rt-runtime"), std::string::npos) << w2;
  EXPECT_EQ(w2.find("normal priority"), std::string::npos) << w2;
}

TEST(RealtimeWarning, IsEmptyWhenEverythingWasGrantedOrNothingAsked) {
  RealtimeSettings settings;
  RealtimeOutcome granted;
  granted.requested = true;
  granted.sched_fifo = true;
  granted.memory_locked = true;
  EXPECT_EQ(RealtimeWarning(settings, granted), "");
  EXPECT_EQ(RealtimeWarning(settings, RealtimeOutcome{}), "");
}

TEST(RealtimeSetup, ImpossibleCpuIsReportedWithTheCpuCount) {
  RealtimeSettings settings;
  settings.cpu = 4000;
  RealtimeOutcome outcome;
  std::thread([&] { outcome = ApplyRealtimeSettings(settings); }).join();
  EXPECT_TRUE(outcome.cpu_requested);
  EXPECT_FALSE(outcome.cpu_pinned);
  const std::string w = RealtimeWarning(settings, outcome);
  EXPECT_NE(w.find("pinning to CPU 4000 failed"), std::string::npos) << w;
  EXPECT_NE(w.find("CPUs"), std::string::npos) << w;
}

TEST(RealtimeSetup, RefusedSchedFifoLeavesTheLoopRunningAtNormalPriority) {
  RobotConfig config = testing::PaperConfig();
  config.loop.realtime.priority = 0;  // not a SCHED_FIFO priority: refused even for root (EINVAL)
  auto made = testing::MakeLoopOnSim(config);
  made.loop->Start();
  const RealtimeReport report = made.loop->RunThread();
  EXPECT_FALSE(report.sched_fifo);
  EXPECT_NE(report.warning.find("SCHED_FIFO priority 0 refused"), std::string::npos) << report.warning;
  // At normal priority on a busy machine cycles may come late: wait up to 2 s.
  const auto start = std::chrono::steady_clock::now();
  Telemetry t = made.loop->ReadTelemetry();
  while (t.seq < 20 && std::chrono::steady_clock::now() - start < std::chrono::seconds(2)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    t = made.loop->ReadTelemetry();
  }
  EXPECT_FALSE(t.loop.realtime);
  EXPECT_GE(t.seq, 20U);
  EXPECT_TRUE(made.loop->Shutdown());
}

TEST(RealtimeSetup, DisabledRealtimeAsksForNothingAndWarnsAboutNothing) {
  RobotConfig config = testing::PaperConfig();
  config.loop.realtime.enabled = false;
  auto made = testing::MakeLoopOnSim(config);
  made.loop->Start();
  const RealtimeReport report = made.loop->RunThread();
  EXPECT_FALSE(report.sched_fifo);
  EXPECT_FALSE(report.memory_locked);
  EXPECT_EQ(report.warning, "");
  EXPECT_TRUE(made.loop->Shutdown());
}

}  // namespace
}  // namespace mecanumd
