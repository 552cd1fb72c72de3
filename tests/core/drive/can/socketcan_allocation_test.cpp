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

#include <dlfcn.h>
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
#define MECANUMD_SANITIZER_BUILD 1
#else
#define MECANUMD_SANITIZER_BUILD 0
#endif

#if !MECANUMD_SANITIZER_BUILD && defined(__x86_64__)
#define MECANUMD_SECCOMP_CHECK 1
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <ucontext.h>
#include <cerrno>
#include <cstddef>
#else
#define MECANUMD_SECCOMP_CHECK 0
#endif

namespace {

thread_local bool t_is_loop_thread = false;
std::atomic<std::uint64_t> g_allocations{0};
std::atomic<std::uint64_t> g_mutex_locks{0};
std::atomic<std::uint64_t> g_syscalls{0};
std::atomic<long> g_first_syscall{-1};

void Count() {
  if (t_is_loop_thread) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
void* Alloc(std::size_t size) {
  Count();
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* AlignedAlloc(std::size_t size, std::align_val_t align) {
  Count();
  void* p = nullptr;
  const auto a = static_cast<std::size_t>(align);
  if (posix_memalign(&p, a < sizeof(void*) ? sizeof(void*) : a, size == 0 ? 1 : size) != 0) throw std::bad_alloc();
  return p;
}

}  // namespace

void* operator new(std::size_t size) { return Alloc(size); }
void* operator new[](std::size_t size) { return Alloc(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  Count();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  Count();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t align) { return AlignedAlloc(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return AlignedAlloc(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if !MECANUMD_SANITIZER_BUILD
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t size) {
  Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  Count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  Count();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  Count();
  *out = __libc_memalign(align, size);
  return *out == nullptr ? ENOMEM : 0;
}
int pthread_mutex_lock(pthread_mutex_t* mutex) {
  using LockFn = int (*)(pthread_mutex_t*);
  static const auto real = reinterpret_cast<LockFn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  if (t_is_loop_thread) g_mutex_locks.fetch_add(1, std::memory_order_relaxed);
  return real(mutex);
}
}  // extern "C"
#endif

namespace mecanumd {
namespace {

using namespace std::chrono_literals;

#if MECANUMD_SECCOMP_CHECK
void OnSigsys(int, siginfo_t* info, void* context) {
  if (t_is_loop_thread) {
    g_syscalls.fetch_add(1, std::memory_order_relaxed);
    long expected = -1;
    g_first_syscall.compare_exchange_strong(expected, info->si_syscall);
  }
  static_cast<ucontext_t*>(context)->uc_mcontext.gregs[REG_RAX] = -ENOSYS;
}

// Allowed: the sleep, the socket's send/recv (sendto/recvfrom), the
// handler's return and what thread exit needs. Everything else traps.
bool InstallSyscallTrap() {
  struct sigaction action {};
  action.sa_sigaction = OnSigsys;
  action.sa_flags = SA_SIGINFO;
  if (sigaction(SIGSYS, &action, nullptr) != 0) return false;
  sock_filter filter[] = {
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(offsetof(seccomp_data, arch))),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, AUDIT_ARCH_X86_64, 1, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(offsetof(seccomp_data, nr))),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_clock_nanosleep, 9, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_sendto, 8, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_recvfrom, 7, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_rt_sigreturn, 6, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_exit, 5, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_exit_group, 4, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_madvise, 3, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_munmap, 2, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_rt_sigprocmask, 1, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_TRAP),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
  };
  sock_fprog program{static_cast<unsigned short>(sizeof(filter) / sizeof(filter[0])), filter};
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return false;
  return prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &program) == 0;
}
#endif

struct HookState {
  bool trap_installed{false};
};

void FlagLoopThread(void* context) {
#if MECANUMD_SECCOMP_CHECK
  static_cast<HookState*>(context)->trap_installed = InstallSyscallTrap();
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
    g_allocations = 0;
    g_mutex_locks = 0;
    g_syscalls = 0;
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
    EXPECT_EQ(g_allocations.load(), 0U) << name;
    EXPECT_EQ(g_mutex_locks.load(), 0U) << name;
    EXPECT_EQ(g_syscalls.load(), 0U) << name << ": first trapped syscall " << g_first_syscall.load();
#if MECANUMD_SECCOMP_CHECK
    EXPECT_TRUE(hook.trap_installed);
#endif
    std::printf("%s: %llu cycles, CAN tx %llu rx %llu queue-full %llu, allocations %llu, mutex locks %llu, "
                "other syscalls %llu (trap %s), overruns %llu\n",
                name, static_cast<unsigned long long>(t.seq),
                static_cast<unsigned long long>(d->counters().tx_frames.load()),
                static_cast<unsigned long long>(d->counters().rx_frames.load()),
                static_cast<unsigned long long>(d->counters().tx_queue_full.load()),
                static_cast<unsigned long long>(g_allocations.load()), static_cast<unsigned long long>(g_mutex_locks.load()),
                static_cast<unsigned long long>(g_syscalls.load()), hook.trap_installed ? "on" : "off",
                static_cast<unsigned long long>(t.loop.overruns));
  }
}

}  // namespace
}  // namespace mecanumd
