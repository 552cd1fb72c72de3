#include "core/loop/control_loop.hpp"

#include "core/loop/controller.hpp"
#include "core/loop/latency_stats.hpp"
#include "core/loop/mpsc_queue.hpp"
#include "core/loop/realtime.hpp"
#include "core/loop/seqlock.hpp"

#include <pthread.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <thread>

namespace mecanumd {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
// The loop thread ends the shutdown ramp after this long even if the
// wheels are not yet at zero (Drive::Stop then zeroes them).
constexpr double kShutdownRampLimitS = 2.0;
// Measured speed below this fraction of a wheel's limit counts as at rest.
constexpr double kAtRestFraction = 0.01;

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

timespec ToTimespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  return ts;
}

enum class LoopState : std::uint8_t { kConstructed, kStepping, kThread, kStopped };

}  // namespace

struct ControlLoop::Impl {
  Impl(const RobotConfig& config, std::unique_ptr<Drive> drive_in)
      : kinematics(config.wheels),
        drive(std::move(drive_in)),
        settings(config.loop),
        controller(kinematics, *drive, LiveLimitsFromConfig(config), events),
        trajectories(kTrajectorySlots, motion::kDefaultTrajectoryCapacity) {
    // Planned motion leads its feedforward by the drive's velocity time
    // constant; only the simulator's is known (other drives: 0).
    TrackingSettings tracking;
    if (config.drive.kind == "sim") tracking.feedforward_lead_s = config.drive.sim.time_constant_s;
    controller.SetTrackingSettings(tracking);
    Telemetry initial;
    controller.FillTelemetry(0.0, initial);
    initial.loop.rate_hz = settings.rate_hz;
    telemetry.Store(initial);
  }

  void RunCycle(double time_s, double dt_s, std::int64_t latency_ns);
  /// The shutdown ramp is over: every wheel commanded zero and measured at
  /// rest (within kAtRestFraction of its limit) in the last cycle, so the
  /// process never ends while a drive still follows a decaying speed.
  [[nodiscard]] bool StoppedForShutdown() const {
    if (!controller.still()) return false;
    for (std::size_t i = 0; i < scratch.wheel_count; ++i) {
      if (std::abs(scratch.wheels[i].measured_rad_s) > kAtRestFraction * scratch.wheels[i].limit_rad_s) return false;
    }
    return true;
  }
  void ThreadMain();

  ChassisKinematics kinematics;
  std::unique_ptr<Drive> drive;
  LoopSettings settings;
  BoundedMpscQueue<Command, kCommandQueueCapacity> commands;
  SeqLock<Telemetry> telemetry;
  EventRing events;
  Controller controller;
  TrajectoryPool trajectories;

  // Loop thread only.
  LatencyStats latency;
  Telemetry scratch;
  std::uint64_t seq{0};
  std::uint64_t overruns{0};
  double compute_us_last{0.0};
  double compute_us_max{0.0};
  double step_time_s{0.0};
  /// The loop thread's time origin (CLOCK_MONOTONIC ns); 0 while stepped.
  std::int64_t clock_origin_ns{0};
  double shutdown_started_s{-1.0};

  // The e-stop latch, outside the queue (see RequestEStop): the requested
  // state, and a count of e-stop requests so that an e-stop cleared before
  // the loop saw it still cancels the motion.
  std::atomic<bool> estop_latch{false};
  std::atomic<std::uint64_t> estop_requests{0};
  std::uint64_t estop_requests_seen{0};  // loop thread only

  std::atomic<LoopState> state{LoopState::kConstructed};
  std::atomic<bool> shutdown_requested{false};
  std::atomic<bool> realtime{false};
  std::atomic<bool> thread_ready{false};
  std::thread thread;
  RealtimeOutcome outcome;  // written by the loop thread before thread_ready
  void (*thread_hook)(void*){nullptr};
  void (*thread_end_hook)(void*){nullptr};
  void* thread_hook_context{nullptr};
  bool drive_stop_result{true};
  int dma_latency_fd{-1};  // held open while the loop thread runs
};

void ControlLoop::Impl::RunCycle(double time_s, double dt_s, std::int64_t latency_ns) {
  const std::int64_t start_ns = MonotonicNs();
  latency.Record(latency_ns, time_s);

  if (shutdown_requested.load(std::memory_order_acquire) && !controller.shutting_down()) {
    controller.RequestShutdown(time_s);
    shutdown_started_s = time_s;
  }
  // The e-stop latch first, so nothing queued can act before it.
  const std::uint64_t estop_requests_now = estop_requests.load(std::memory_order_acquire);
  if (estop_requests_now != estop_requests_seen) {
    estop_requests_seen = estop_requests_now;
    controller.LatchEStop(time_s);
  }
  if (!estop_latch.load(std::memory_order_acquire)) controller.ClearEStop(time_s);

  // Drain: discrete commands are applied in order; among motion commands
  // the newest wins because each replaces the previous one. Bounded so that
  // producers cannot keep the loop here.
  Command command;
  for (std::size_t n = 0; n < kCommandQueueCapacity && commands.TryPop(command); ++n) {
    // On the real clock a command's age counts from its submission; stepped
    // (tests, benchmarks) loop time is not the monotonic clock, so from now.
    const double received_s =
        clock_origin_ns > 0 && command.submitted_ns > 0 ? static_cast<double>(command.submitted_ns - clock_origin_ns) * 1e-9 : time_s;
    controller.Handle(command, time_s, std::clamp(received_s, 0.0, time_s));
  }

  controller.Cycle(time_s, dt_s, scratch);

  scratch.seq = ++seq;
  scratch.time_s = time_s;
  LoopStats& stats = scratch.loop;
  stats.rate_hz = settings.rate_hz;
  stats.cycles = seq;
  stats.overruns = overruns;
  stats.realtime = realtime.load(std::memory_order_relaxed);
  stats.latency_window = latency.window();
  stats.latency_total = latency.total();
  stats.latency_histogram = latency.histogram();
  stats.latency_sum_us = latency.sum_us();
  stats.compute_us_last = compute_us_last;  // of the previous cycle: this one is not over yet
  stats.compute_us_max = compute_us_max;
  stats.events_dropped = events.dropped();
  telemetry.Store(scratch);

  compute_us_last = static_cast<double>(MonotonicNs() - start_ns) * 1e-3;
  compute_us_max = std::max(compute_us_max, compute_us_last);
}

void ControlLoop::Impl::ThreadMain() {
  pthread_setname_np(pthread_self(), "mecanumd-loop");  // visible in top -H, ps -L
  outcome = ApplyRealtimeSettings(settings.realtime);
  realtime.store(outcome.sched_fifo, std::memory_order_relaxed);
  if (thread_hook != nullptr) thread_hook(thread_hook_context);
  thread_ready.store(true, std::memory_order_release);

  const auto period_ns = static_cast<std::int64_t>(static_cast<double>(kNsPerS) / settings.rate_hz);
  const std::int64_t origin_ns = MonotonicNs();
  clock_origin_ns = origin_ns;
  std::int64_t deadline_ns = origin_ns + period_ns;
  std::int64_t previous_wake_ns = origin_ns;
  for (;;) {
    const timespec deadline = ToTimespec(deadline_ns);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
    }
    const std::int64_t wake_ns = MonotonicNs();
    const double time_s = static_cast<double>(wake_ns - origin_ns) * 1e-9;
    // The measured period drives the ramps, the simulator and the odometry;
    // clamped so a long stall cannot turn into one giant step.
    const double dt_s = std::clamp(static_cast<double>(wake_ns - previous_wake_ns) * 1e-9, 1e-6, 0.1);
    previous_wake_ns = wake_ns;
    RunCycle(time_s, dt_s, wake_ns - deadline_ns);

    if (controller.shutting_down() &&
        (StoppedForShutdown() || time_s - shutdown_started_s >= kShutdownRampLimitS)) {
      break;
    }

    // Next deadline; if it has passed already, count the missed ones and
    // skip to the next future deadline rather than bursting to catch up.
    deadline_ns += period_ns;
    const std::int64_t now_ns = MonotonicNs();
    if (now_ns >= deadline_ns) {
      const std::int64_t missed = (now_ns - deadline_ns) / period_ns + 1;
      const double late_us = static_cast<double>(now_ns - deadline_ns) * 1e-3;
      overruns += static_cast<std::uint64_t>(missed);
      deadline_ns += missed * period_ns;
      events.TryPush(LoopEvent{LoopEventKind::kOverrun, time_s, -1, DriveFault::kNone, late_us});
    }
  }
  if (thread_end_hook != nullptr) thread_end_hook(thread_hook_context);
}

ControlLoop::ControlLoop(const RobotConfig& config, std::unique_ptr<Drive> drive) {
  if (!drive) throw std::invalid_argument("ControlLoop: a drive is required");
  if (!(config.loop.rate_hz >= kMinRateHz && config.loop.rate_hz <= kMaxRateHz)) {
    throw std::invalid_argument("ControlLoop: loop.rate_hz must be between 50 and 5000 (got " +
                                std::to_string(config.loop.rate_hz) + ")");
  }
  impl_ = std::make_unique<Impl>(config, std::move(drive));
}

ControlLoop::~ControlLoop() {
  if (impl_ && running()) Shutdown();
}

bool ControlLoop::TrySubmit(const Command& command) {
  if (command.kind == CommandKind::kEStop) {
    RequestEStop();
    return true;
  }
  if (command.kind == CommandKind::kEStopClear) {
    RequestEStopClear();
    return true;
  }
  Command stamped = command;
  if (stamped.submitted_ns == 0) stamped.submitted_ns = MonotonicNs();
  return impl_->commands.TryPush(stamped);
}

void ControlLoop::RequestEStop() {
  // Latch before counting: a loop that sees the new count also sees the latch.
  impl_->estop_latch.store(true, std::memory_order_release);
  impl_->estop_requests.fetch_add(1, std::memory_order_acq_rel);
}

void ControlLoop::RequestEStopClear() { impl_->estop_latch.store(false, std::memory_order_release); }

bool ControlLoop::estop_latched() const { return impl_->estop_latch.load(std::memory_order_acquire); }

Telemetry ControlLoop::ReadTelemetry() const { return impl_->telemetry.Load(); }

std::optional<LoopEvent> ControlLoop::TryPopEvent() { return impl_->events.TryPop(); }

std::uint64_t ControlLoop::dropped_events() const { return impl_->events.dropped(); }

const ChassisKinematics& ControlLoop::kinematics() const { return impl_->kinematics; }

TrajectoryPool& ControlLoop::trajectories() { return impl_->trajectories; }

std::string_view ControlLoop::backend_kind() const { return impl_->drive->kind(); }

bool ControlLoop::running() const {
  const LoopState s = impl_->state.load(std::memory_order_acquire);
  return s == LoopState::kStepping || s == LoopState::kThread;
}

double ControlLoop::rate_hz() const { return impl_->settings.rate_hz; }

void ControlLoop::Start(Activation activation) {
  if (impl_->state.load() != LoopState::kConstructed) {
    throw std::logic_error("ControlLoop::Start: already started (or shut down)");
  }
  Drive& drive = *impl_->drive;
  drive.Configure();
  if (activation == Activation::kBeforeLoop) {
    drive.Activate();
  } else {
    drive.BeginActivate();
  }
  // The snapshot before the first cycle shows the drive as it now is.
  Telemetry initial = impl_->telemetry.Load();
  impl_->controller.FillTelemetry(0.0, initial);
  impl_->telemetry.Store(initial);
  impl_->state.store(LoopState::kStepping);
}

void ControlLoop::Step(double dt_s) {
  if (impl_->state.load(std::memory_order_relaxed) != LoopState::kStepping) {
    throw std::logic_error("ControlLoop::Step: needs Start() and cannot be mixed with RunThread()");
  }
  impl_->step_time_s += dt_s;
  impl_->RunCycle(impl_->step_time_s, dt_s, 0);
}

RealtimeReport ControlLoop::RunThread() {
  if (impl_->state.load() != LoopState::kStepping || impl_->seq != 0) {
    throw std::logic_error("ControlLoop::RunThread: needs Start() and cannot follow Step()");
  }
  impl_->state.store(LoopState::kThread);
  if (impl_->settings.realtime.enabled) impl_->dma_latency_fd = RequestZeroCpuDmaLatency();
  impl_->thread = std::thread([impl = impl_.get()] { impl->ThreadMain(); });
  while (!impl_->thread_ready.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  RealtimeReport report;
  report.sched_fifo = impl_->outcome.sched_fifo;
  report.memory_locked = impl_->outcome.memory_locked;
  report.locked_bytes = impl_->outcome.locked_bytes;
  report.cpu_pinned = impl_->outcome.cpu_pinned;
  report.cpu_dma_latency_zero = impl_->dma_latency_fd >= 0;
  report.warning = RealtimeWarning(impl_->settings.realtime, impl_->outcome);
  return report;
}

bool ControlLoop::Shutdown(std::chrono::milliseconds timeout) {
  const LoopState s = impl_->state.load();
  if (s == LoopState::kStopped) return impl_->drive_stop_result;
  impl_->shutdown_requested.store(true, std::memory_order_release);
  if (s == LoopState::kThread) {
    // The loop ramps down at the e-stop deceleration and leaves by itself
    // (within kShutdownRampLimitS).
    impl_->thread.join();
    ReleaseCpuDmaLatency(impl_->dma_latency_fd);
    impl_->dma_latency_fd = -1;
  } else if (s == LoopState::kStepping) {
    // Stepping mode: run the same ramp with the nominal period.
    const double dt_s = 1.0 / impl_->settings.rate_hz;
    const auto max_cycles = static_cast<int>(kShutdownRampLimitS * impl_->settings.rate_hz) + 1;
    for (int i = 0; i < max_cycles; ++i) {
      impl_->step_time_s += dt_s;
      impl_->RunCycle(impl_->step_time_s, dt_s, 0);
      if (impl_->StoppedForShutdown()) break;
    }
  }
  impl_->state.store(LoopState::kStopped);
  impl_->drive_stop_result = impl_->drive->Deactivate(timeout);
  return impl_->drive_stop_result;
}

std::vector<LatencyBin> ControlLoop::LatencyHistogram() const {
  if (impl_->state.load() == LoopState::kThread) {
    throw std::logic_error("ControlLoop::LatencyHistogram: the loop thread is running; call it after Shutdown()");
  }
  std::vector<LatencyBin> out;
  const auto& bins = impl_->latency.bins();
  for (std::size_t b = 0; b < bins.size(); ++b) {
    if (bins[b] != 0) out.push_back(LatencyBin{LatencyStats::BinLowerUs(b), bins[b]});
  }
  return out;
}

void ControlLoop::SetLoopThreadHookForTesting(void (*before_first_cycle)(void* context), void* context,
                                              void (*after_last_cycle)(void* context)) {
  impl_->thread_hook = before_first_cycle;
  impl_->thread_end_hook = after_last_cycle;
  impl_->thread_hook_context = context;
}

}  // namespace mecanumd
