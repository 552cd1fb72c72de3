// The real-time rules with the SocketCAN backend, by the approach of
// tests/core/loop/loop_allocation_test.cpp: on the loop thread, no heap
// allocation (global operator new and malloc counted), no mutex
// (pthread_mutex_lock interposed) and no system call besides the sleep and
// the non-blocking CAN socket I/O (a seccomp filter traps every other one).
// The loop runs 2 s in real time at 1 kHz (CAN at 100 Hz) against simulated
// nodes on their own thread, through motion, a heartbeat loss, an e-stop,
// the asynchronous fault reset and a peer that stops reading.

#include "can_test_support.hpp"
#include "loop_test_support.hpp"

#include <gtest/gtest.h>

#include "rt_probe.hpp"

namespace mecanumd {
namespace {

using namespace std::chrono_literals;


struct HookState {
  bool trap_installed{false};
};

void FlagLoopThread(void* context) {
#if MECANUMD_SECCOMP_CHECK
  static_cast<HookState*>(context)->trap_installed = InstallSyscallTrap({SYS_clock_nanosleep, SYS_sendto, SYS_recvfrom});
#else
  (void)context;
#endif
  t_is_loop_thread = true;
}
void UnflagLoopThread(void*) { t_is_loop_thread = false; }

TEST(SocketCanAllocation, RealTimeLoopOnCanMakesNoAllocationLockOrOtherSyscall) {
  for (CanProtocol p : {CanProtocol::kOdrive, CanProtocol::kCia402}) {
    RobotConfig config = testing::CanConfig(p, 1000.0, 100.0);
    config.drive.socketcan.drive_watchdog_s = 0.5;  // real time on a shared machine
    auto [host, bus_end] = can::CanSocket::Pair();
    can::sim::SimBus bus(std::move(bus_end));
    can::sim::AddNodesFromConfig(config, bus);
    bus.RunThread(0.001);
    auto drive = std::make_unique<SocketCanDrive>(config, std::move(host));
    SocketCanDrive* d = drive.get();
    ControlLoop loop(config, std::move(drive));
    HookState hook;
    loop.SetLoopThreadHookForTesting(FlagLoopThread, &hook, UnflagLoopThread);
    loop.Start();  // off the loop: configure + enable, may allocate
    g_loop_allocations = 0;
    g_loop_mutex_locks = 0;
    g_loop_syscalls = 0;
    g_first_syscall = -1;
    (void)loop.RunThread();
    const auto start = std::chrono::steady_clock::now();
    bool lost = false, cleared = false, estop = false, estop_clear = false, paused = false;
    bool saw_fault = false, saw_pending = false;
    while (std::chrono::steady_clock::now() - start < 2400ms) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      (void)loop.TrySubmit(testing::TwistCommand(0.2, 0.1, 0.3));
      if (t > 0.4 && !lost) {
        lost = true;
        bus.With([](can::sim::SimBus& b) { b.node(2).faults.heartbeat_stopped = true; });
      }
      const Telemetry tel = loop.ReadTelemetry();
      saw_fault = saw_fault || tel.mode == Mode::kFault;
      saw_pending = saw_pending || tel.fault_reset_pending;
      if (t > 1.0 && !cleared) {
        cleared = true;
        bus.With([](can::sim::SimBus& b) { b.node(2).faults.heartbeat_stopped = false; });
        (void)loop.TrySubmit(testing::SimpleCommand(CommandKind::kFaultClear));
      }
      if (t > 1.5 && !estop) {
        estop = true;
        (void)loop.TrySubmit(testing::SimpleCommand(CommandKind::kEStop));
      }
      if (t > 1.7 && !estop_clear) {
        estop_clear = true;
        (void)loop.TrySubmit(testing::SimpleCommand(CommandKind::kEStopClear));
      }
      if (t > 2.0 && !paused) {
        paused = true;  // the nodes stop reading: the TX queue fills
        bus.With([](can::sim::SimBus& b) {
          b.paused = true;
          for (std::size_t w = 0; w < 4; ++w) b.node(w).faults.watchdog_off = true;
        });
      }
      while (loop.TryPopEvent()) {
      }
      std::this_thread::sleep_for(2ms);
    }
    const Telemetry t = loop.ReadTelemetry();
    (void)loop.Shutdown(100ms);
    bus.StopThread();
    const char* name = p == CanProtocol::kOdrive ? "odrive" : "cia402";
    EXPECT_GT(t.seq, 1500U) << name;
    EXPECT_TRUE(saw_fault) << name;
    EXPECT_TRUE(saw_pending) << name;
    EXPECT_GT(d->counters().tx_frames.load(), 500U) << name;
    EXPECT_GT(d->counters().rx_frames.load(), 500U) << name;
    EXPECT_EQ(g_loop_allocations.load(), 0U) << name;
    EXPECT_EQ(g_loop_mutex_locks.load(), 0U) << name;
    EXPECT_EQ(g_loop_syscalls.load(), 0U) << name << ": first trapped syscall " << g_first_syscall.load();
#if MECANUMD_SECCOMP_CHECK
    EXPECT_TRUE(hook.trap_installed);
#endif
    std::printf("%s: %llu cycles, CAN tx %llu rx %llu queue-full %llu, allocations %llu, mutex locks %llu, "
                "other syscalls %llu (trap %s), overruns %llu\n",
                name, static_cast<unsigned long long>(t.seq),
                static_cast<unsigned long long>(d->counters().tx_frames.load()),
                static_cast<unsigned long long>(d->counters().rx_frames.load()),
                static_cast<unsigned long long>(d->counters().tx_queue_full.load()),
                static_cast<unsigned long long>(g_loop_allocations.load()), static_cast<unsigned long long>(g_loop_mutex_locks.load()),
                static_cast<unsigned long long>(g_loop_syscalls.load()), hook.trap_installed ? "on" : "off",
                static_cast<unsigned long long>(t.loop.overruns));
  }
}

}  // namespace
}  // namespace mecanumd
