// Proves the loop's real-time rules on the thread that runs the cycles:
//  - no heap allocation: this binary replaces the global operator new/delete
//    (and, outside sanitizer builds, malloc & co.) with versions that count
//    calls made by a thread flagged as the loop thread;
//  - no mutex: pthread_mutex_lock is interposed and counted the same way
//    (outside sanitizer builds, whose runtimes intercept it themselves);
//  - no system call besides the sleep: a seccomp filter on the loop thread
//    traps every syscall that is not clock_nanosleep (or needed by thread
//    exit) and counts it (x86-64, outside sanitizer builds).
// Stepping mode runs 100,000+ cycles through every command kind on a thread
// flagged from its first cycle; real-time mode runs 2 s at 1 kHz with
// RunThread, the flag being set by the loop-thread hook just before the first
// cycle (thread start-up allocations are allowed).

#include "loop_test_support.hpp"

#include "core/motion/planner.hpp"
#include "core/motion/trajectory.hpp"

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
std::atomic<std::uint64_t> g_loop_allocations{0};
std::atomic<std::uint64_t> g_loop_mutex_locks{0};
std::atomic<std::uint64_t> g_loop_syscalls{0};
std::atomic<long> g_first_syscall{-1};

void CountAllocation() {
  if (t_is_loop_thread) g_loop_allocations.fetch_add(1, std::memory_order_relaxed);
}

void* CountedAlloc(std::size_t size) {
  CountAllocation();
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

void* CountedAlignedAlloc(std::size_t size, std::align_val_t align) {
  CountAllocation();
  void* p = nullptr;
  const auto a = static_cast<std::size_t>(align);
  if (posix_memalign(&p, a < sizeof(void*) ? sizeof(void*) : a, size == 0 ? 1 : size) != 0) throw std::bad_alloc();
  return p;
}

}  // namespace

void* operator new(std::size_t size) { return CountedAlloc(size); }
void* operator new[](std::size_t size) { return CountedAlloc(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  CountAllocation();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  CountAllocation();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t align) { return CountedAlignedAlloc(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return CountedAlignedAlloc(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if !MECANUMD_SANITIZER_BUILD
// glibc's own entry points, so that plain malloc calls are counted too.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  CountAllocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  CountAllocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  CountAllocation();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  CountAllocation();
  *out = __libc_memalign(align, size);
  return *out == nullptr ? ENOMEM : 0;
}

int pthread_mutex_lock(pthread_mutex_t* mutex) {
  using LockFn = int (*)(pthread_mutex_t*);
  static const auto real = reinterpret_cast<LockFn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  if (t_is_loop_thread) g_loop_mutex_locks.fetch_add(1, std::memory_order_relaxed);
  return real(mutex);
}
}  // extern "C"
#endif

namespace mecanumd {
namespace {

using namespace std::chrono_literals;
using testing::MakeLoopOnSim;
using testing::PaperConfig;
using testing::SimpleCommand;
using testing::TwistCommand;

#if MECANUMD_SECCOMP_CHECK
void OnSigsys(int, siginfo_t* info, void* context) {
  // Only while the thread runs cycles: thread exit may map memory and
  // that is not the loop's business.
  if (t_is_loop_thread) {
    g_loop_syscalls.fetch_add(1, std::memory_order_relaxed);
    long expected = -1;
    g_first_syscall.compare_exchange_strong(expected, info->si_syscall);
  }
  // The trapped call "fails" with ENOSYS and the thread goes on.
  static_cast<ucontext_t*>(context)->uc_mcontext.gregs[REG_RAX] = -ENOSYS;
}

// Traps every syscall of the calling thread except clock_nanosleep (when
// `allow_sleep`), the handler's rt_sigreturn and the few that thread exit
// needs.
bool InstallSyscallTrap(bool allow_sleep) {
  struct sigaction action {};
  action.sa_sigaction = OnSigsys;
  action.sa_flags = SA_SIGINFO;
  if (sigaction(SIGSYS, &action, nullptr) != 0) return false;
  const unsigned sleep_nr = allow_sleep ? SYS_clock_nanosleep : 0xFFFFFFFFU;
  sock_filter filter[] = {
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(offsetof(seccomp_data, arch))),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, AUDIT_ARCH_X86_64, 1, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(offsetof(seccomp_data, nr))),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, sleep_nr, 7, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_rt_sigreturn, 6, 0),  // the SIGSYS handler's return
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

void ResetCounters() {
  g_loop_allocations.store(0);
  g_loop_mutex_locks.store(0);
  g_loop_syscalls.store(0);
  g_first_syscall.store(-1);
}

// Planned motion for the script: trajectories built before the counting
// starts (planning allocates; it runs off the loop in the server too).
const motion::Trajectory* g_plan_a = nullptr;
const motion::Trajectory* g_plan_b = nullptr;

void BuildPlans(const ControlLoop& loop, const RobotConfig& config) {
  static motion::Trajectory a(1 << 14);
  static motion::Trajectory b(1 << 14);
  const auto m = static_cast<Eigen::Index>(config.wheels.size());
  WheelVector speed(m), accel(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    speed[i] = config.wheels[static_cast<std::size_t>(i)].max_wheel_speed_rad_s;
    accel[i] = config.wheel_limits[static_cast<std::size_t>(i)].max_accel_rad_s2;
  }
  const motion::WheelLimitSet limits = motion::ScaledLimits(speed, accel, 0.9);
  const motion::Plan pa = motion::MakePlan(loop.kinematics(), limits, {}, motion::GotoRequest(0.3, 0.2, 0.5));
  a.Fill(pa.path, pa.profile, 0.001);
  motion::PathRequest square;
  square.waypoints = {{0.2, 0, {}}, {0.2, 0.2, {}}, {0, 0.2, {}}};
  const motion::Plan pb = motion::MakePlan(loop.kinematics(), limits, {}, square);
  b.Fill(pb.path, pb.profile, 0.001);
  g_plan_a = &a;
  g_plan_b = &b;
}

Command PlanCommand(const motion::Trajectory* trajectory, std::uint64_t id) {
  Command c = SimpleCommand(CommandKind::kPlan);
  c.trajectory = trajectory;
  c.plan_id = id;
  return c;
}

// One scripted pass through every command kind and loop state; `cycle`
// counts from 0. Called on the loop thread in stepping mode, so it must not
// allocate either (Command is a plain value).
void SubmitScripted(ControlLoop& loop, SimDrive& drive, const LiveLimits& limits, std::uint64_t cycle) {
  const std::uint64_t phase = cycle % 4000;
  Command c;
  switch (phase) {
    case 0: c = TwistCommand(0.4, 0.2, 0.5); break;
    case 300: c = TwistCommand(3.0, 1.0, 2.0, Frame::kWorld, 5); break;  // saturated, world frame
    case 600: c = SimpleCommand(CommandKind::kCommanderLost, 5); break;
    case 800:
      c = SimpleCommand(CommandKind::kWheels);
      c.wheel_count = 4;
      c.wheel_speed_rad_s = {40.0, -10.0, 5.0, 0.0};
      break;
    case 1000: c = SimpleCommand(CommandKind::kStop); break;
    case 1200: c = TwistCommand(0.3, 0.0, 0.0); break;
    case 1300: c = SimpleCommand(CommandKind::kEStop); break;
    case 1350: c = TwistCommand(0.3, 0.0, 0.0); break;  // rejected
    case 1500: c = SimpleCommand(CommandKind::kEStopClear); break;
    case 1600: c = TwistCommand(0.0, 0.5, 0.0); break;  // then the watchdog fires at 2100
    case 2300: c = TwistCommand(0.5, 0.0, 0.0); break;
    case 2400: drive.InjectFault(WheelIndex{1}, DriveFault::kDriveError); return;
    case 2500: c = SimpleCommand(CommandKind::kFaultClear); break;
    case 2600:
      c = SimpleCommand(CommandKind::kSetLimits);
      c.limits = limits;
      c.limits.max_wheel_speed_rad_s[0] = 20.0;
      break;
    case 2700:
      c = SimpleCommand(CommandKind::kOdometryReset);
      c.pose = Pose2d{0.0, 0.0, 0.0};
      break;
    case 2800:
      c = SimpleCommand(CommandKind::kSetLimits);
      c.limits = limits;
      break;
    // Planned motion: track (feedforward + feedback, progress monitor), a
    // twist refused during the plan, a plan replacing a plan, a preempting
    // twist, a stop.
    case 3000:
      c = SimpleCommand(CommandKind::kOdometryReset);
      c.pose = Pose2d{0.0, 0.0, 0.0};
      break;
    case 3001: c = PlanCommand(g_plan_a, 2 * cycle + 1); break;
    case 3100: c = TwistCommand(0.3, 0.0, 0.0); break;  // refused: a plan runs
    case 3400: c = PlanCommand(g_plan_b, 2 * cycle + 2); break;
    case 3800:
      c = TwistCommand(0.1, 0.0, 0.0);
      c.preempt = true;
      break;
    case 3900: c = SimpleCommand(CommandKind::kStop); break;
    default:
      if (phase > 2900 && phase < 3000) {
        (void)loop.TrySubmit(TwistCommand(0.1, 0.1, 0.1));  // a burst: the queue fills up, TrySubmit says no
      }
      return;
  }
  (void)loop.TrySubmit(c);
}

TEST(LoopAllocation, SteppingModeMakesNoAllocationLockOrSyscallOverOneHundredThousandCycles) {
  RobotConfig config = PaperConfig();
  config.drive.sim.noise_rad_s = 0.01;  // exercise the noise path too
  config.drive.sim.encoder_counts_per_rev = 4096;
  auto made = MakeLoopOnSim(config);
  made.loop->Start();
  const LiveLimits limits = LiveLimitsFromConfig(config);
  BuildPlans(*made.loop, config);
  constexpr std::uint64_t kCycles = 120'000;
  ResetCounters();
  bool trap_installed = false;
  std::uint64_t events = 0;
  std::uint64_t plans_started = 0;
  std::uint64_t plans_ended = 0;
  std::uint64_t last_seq = 0;
  // A fresh thread, because a seccomp filter cannot be removed again.
  std::thread stepper([&] {
#if MECANUMD_SECCOMP_CHECK
    trap_installed = InstallSyscallTrap(/*allow_sleep=*/false);
#endif
    t_is_loop_thread = true;
    for (std::uint64_t cycle = 0; cycle < kCycles; ++cycle) {
      SubmitScripted(*made.loop, *made.drive, limits, cycle);
      made.loop->Step(0.001);
      while (const auto e = made.loop->TryPopEvent()) {
        ++events;
        if (e->kind == LoopEventKind::kPlanStarted) ++plans_started;
        if (e->kind == LoopEventKind::kPlanEnded) ++plans_ended;
      }
    }
    last_seq = made.loop->ReadTelemetry().seq;
    t_is_loop_thread = false;
  });
  stepper.join();
  EXPECT_EQ(last_seq, kCycles);
  EXPECT_GT(events, 100U);  // watchdog, e-stop, fault... were really exercised
  EXPECT_GT(plans_started, 50U);  // planned motion too: two plans per script pass
  EXPECT_GT(plans_ended, 50U);
  EXPECT_EQ(g_loop_allocations.load(), 0U);
  EXPECT_EQ(g_loop_mutex_locks.load(), 0U);
  EXPECT_EQ(g_loop_syscalls.load(), 0U) << "first trapped syscall number: " << g_first_syscall.load();
#if MECANUMD_SECCOMP_CHECK
  EXPECT_TRUE(trap_installed);
#endif
  std::printf("stepping: %llu cycles, %llu events, allocations %llu, mutex locks %llu, syscalls %llu (trap %s)\n",
              static_cast<unsigned long long>(kCycles), static_cast<unsigned long long>(events),
              static_cast<unsigned long long>(g_loop_allocations.load()),
              static_cast<unsigned long long>(g_loop_mutex_locks.load()),
              static_cast<unsigned long long>(g_loop_syscalls.load()), trap_installed ? "on" : "off");
}

struct HookState {
  bool trap_installed{false};
};

void FlagLoopThread(void* context) {
#if MECANUMD_SECCOMP_CHECK
  static_cast<HookState*>(context)->trap_installed = InstallSyscallTrap(/*allow_sleep=*/true);
#else
  (void)context;
#endif
  t_is_loop_thread = true;
}

void UnflagLoopThread(void*) { t_is_loop_thread = false; }

TEST(LoopAllocation, RealTimeThreadMakesNoAllocationLockOrSyscallBesidesTheSleep) {
  RobotConfig config = PaperConfig();
  auto made = MakeLoopOnSim(config);
  HookState hook;
  made.loop->SetLoopThreadHookForTesting(FlagLoopThread, &hook, UnflagLoopThread);
  made.loop->Start();
  const LiveLimits limits = LiveLimitsFromConfig(config);
  BuildPlans(*made.loop, config);
  ResetCounters();
  (void)made.loop->RunThread();
  // Commands from this (non-loop) thread: the script, driven by the loop's
  // own cycle count, for 2 s.
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t submitted_up_to = 0;
  while (std::chrono::steady_clock::now() - start < 2s) {
    const std::uint64_t seq = made.loop->ReadTelemetry().seq;
    for (; submitted_up_to < seq; ++submitted_up_to) {
      SubmitScripted(*made.loop, *made.drive, limits, submitted_up_to);
    }
    while (made.loop->TryPopEvent()) {
    }
    std::this_thread::sleep_for(1ms);
  }
  const Telemetry t = made.loop->ReadTelemetry();
  EXPECT_TRUE(made.loop->Shutdown());
  EXPECT_GT(t.seq, 1500U);
  std::printf("overruns %llu, latency p50 %.0f us p99 %.0f us max %.1f us\n",
              static_cast<unsigned long long>(t.loop.overruns), t.loop.latency_total.p50_us,
              t.loop.latency_total.p99_us, t.loop.latency_total.max_us);
  EXPECT_EQ(g_loop_allocations.load(), 0U);
  EXPECT_EQ(g_loop_mutex_locks.load(), 0U);
  EXPECT_EQ(g_loop_syscalls.load(), 0U) << "first trapped syscall number: " << g_first_syscall.load();
#if MECANUMD_SECCOMP_CHECK
  EXPECT_TRUE(hook.trap_installed);
#endif
  std::printf("real time: %llu cycles, allocations %llu, mutex locks %llu, syscalls %llu (trap %s), realtime %d\n",
              static_cast<unsigned long long>(t.seq), static_cast<unsigned long long>(g_loop_allocations.load()),
              static_cast<unsigned long long>(g_loop_mutex_locks.load()),
              static_cast<unsigned long long>(g_loop_syscalls.load()), hook.trap_installed ? "on" : "off",
              t.loop.realtime ? 1 : 0);
}

// The counters themselves work (so a zero above means something).
TEST(LoopAllocation, CountersSeeAllocationsAndLocksOnAFlaggedThread) {
  ResetCounters();
  std::thread flagged([] {
    t_is_loop_thread = true;
    auto* p = new int(3);
    delete p;
    void* q = std::malloc(16);
    std::free(q);
#if !MECANUMD_SANITIZER_BUILD
    pthread_mutex_t m = PTHREAD_MUTEX_INITIALIZER;
    pthread_mutex_lock(&m);
    pthread_mutex_unlock(&m);
#endif
    t_is_loop_thread = false;
  });
  flagged.join();
  EXPECT_GE(g_loop_allocations.load(), MECANUMD_SANITIZER_BUILD ? 1U : 2U);
  EXPECT_EQ(g_loop_mutex_locks.load(), MECANUMD_SANITIZER_BUILD ? 0U : 1U);
}

#if MECANUMD_SECCOMP_CHECK
TEST(LoopAllocation, SyscallTrapCatchesASyscall) {
  ResetCounters();
  std::thread trapped([] {
    if (!InstallSyscallTrap(false)) return;
    t_is_loop_thread = true;
    (void)syscall(SYS_getppid);
    t_is_loop_thread = false;
  });
  trapped.join();
  EXPECT_EQ(g_loop_syscalls.load(), 1U);
  EXPECT_EQ(g_first_syscall.load(), SYS_getppid);
}
#endif

}  // namespace
}  // namespace mecanumd
