#pragma once
// The fixed-rate control loop: the only owner of the drive, the kinematics
// state and the odometry. Other threads talk to it only through the lock-free
// command queue (in) and the telemetry seqlock and event ring (out).
//
// Two ways to run it:
//  - stepping mode (tests): call Start() then Step(dt_s) N times from one thread;
//    no real time, exact and deterministic;
//  - real-time mode: Start() then RunThread(); the loop thread sleeps to absolute
//    deadlines (clock_nanosleep TIMER_ABSTIME) at loop.rate_hz.

#include "core/config/robot_config.hpp"
#include "core/drive/drive.hpp"
#include "core/kinematics/kinematics.hpp"
#include "core/loop/command.hpp"
#include "core/loop/telemetry.hpp"
#include "core/loop/trajectory_pool.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mecanumd {

/// What the real-time setup obtained (filled before the loop starts).
struct RealtimeReport {
  bool sched_fifo{false};
  bool memory_locked{false};
  std::size_t locked_bytes{0};  ///< memory the process holds locked after the setup (VmLck)
  bool cpu_pinned{false};
  bool cpu_dma_latency_zero{false};  ///< /dev/cpu_dma_latency held at 0 us while the thread runs (as cyclictest does)
  std::string warning;  ///< empty when everything asked for was granted
};

/// One bin of the fine wake-up latency histogram.
struct LatencyBin {
  double lower_us{0.0};  ///< bin covers [lower_us, next bin's lower_us); 1 us wide below 4096 us
  std::uint64_t count{0};
};

/// Capacity of the command queue (TrySubmit returns false beyond it).
inline constexpr std::size_t kCommandQueueCapacity = 64;
/// Allowed loop.rate_hz.
inline constexpr double kMinRateHz = 50.0;
inline constexpr double kMaxRateHz = 5000.0;

class ControlLoop {
 public:
  /// Builds the kinematics from a validated config (throws LayoutError on a
  /// bad layout). Takes ownership of the drive. Not RT.
  ControlLoop(const RobotConfig& config, std::unique_ptr<Drive> drive);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // ---- any thread, lock-free, never blocks the loop ----

  /// Enqueues a command for the next cycle. Returns false if the bounded
  /// queue is full (the caller reports 503; nothing is dropped silently).
  /// kEStop and kEStopClear never queue: they go to RequestEStop() and
  /// RequestEStopClear() and always succeed.
  [[nodiscard]] bool TrySubmit(const Command& command);

  /// Latches the e-stop, wait-free, outside the command queue: the loop reads
  /// the latch at the start of every cycle, before it drains the queue, so the
  /// e-stop takes effect in the next cycle however full the queue is, and
  /// every motion command still queued or sent later is refused. A clear that
  /// follows before that cycle still cancels the motion that was running.
  void RequestEStop();
  /// Clears the latch (applied at the start of the next cycle; the robot stays
  /// still until a new motion command).
  void RequestEStopClear();
  /// The latch as last requested: true from the moment RequestEStop() returns
  /// until a RequestEStopClear(). Replies to clients are decided on this, so
  /// they agree with an e-stop or clear already answered.
  [[nodiscard]] bool estop_latched() const;

  /// The newest telemetry snapshot (retries while the loop is mid-write;
  /// the loop itself never waits for readers).
  [[nodiscard]] Telemetry ReadTelemetry() const;

  /// Pops the oldest loop event, for the single logging consumer.
  [[nodiscard]] std::optional<LoopEvent> TryPopEvent();

  /// The trajectory slots kPlan commands point into (server threads only;
  /// allocated with the loop, so they outlive every command that names them).
  [[nodiscard]] TrajectoryPool& trajectories();

  /// Immutable geometry (safe from any thread).
  [[nodiscard]] const ChassisKinematics& kinematics() const;
  [[nodiscard]] std::string_view backend_kind() const;
  /// True between Start() and the end of Shutdown().
  [[nodiscard]] bool running() const;
  /// The configured loop.rate_hz.
  [[nodiscard]] double rate_hz() const;
  /// Loop events lost because the event ring was full (also in telemetry).
  [[nodiscard]] std::uint64_t dropped_events() const;

  /// The fine wake-up latency histogram since start, non-empty bins only
  /// (e.g. for benchmarks that merge runs). Not RT, allocates. Reads loop
  /// state: call it only after Shutdown() or, in stepping mode, between Step()s.
  [[nodiscard]] std::vector<LatencyBin> LatencyHistogram() const;

  // ---- control of the lifecycle (one non-RT thread) ----

  /// Starts the drive (throws std::runtime_error if it cannot). Required
  /// before Step() or RunThread().
  void Start();

  /// Stepping mode: one cycle with a fixed dt and simulated time. Same code
  /// path as the thread's cycle. Must not be mixed with RunThread().
  void Step(double dt_s);

  /// Real-time mode: starts the loop thread with the configured rate and
  /// real-time settings; returns what was obtained.
  RealtimeReport RunThread();

  /// Ramps the wheels to zero (estop deceleration), stops the thread, then
  /// tells the drive to stop and waits for its confirmation or `timeout`.
  /// Returns true if the drive confirmed.
  /// In stepping mode the same ramp runs inline at the nominal period.
  /// Idempotent (a second call returns the first result).
  bool Shutdown(std::chrono::milliseconds timeout = std::chrono::milliseconds(500));

  /// Tests only: `before_first_cycle(context)` runs on the loop thread after
  /// its real-time setup and before its first cycle, `after_last_cycle(context)`
  /// on the loop thread after its last cycle (e.g. to flag the thread for an
  /// allocation counter). Either may be null. Call before RunThread().
  void SetLoopThreadHookForTesting(void (*before_first_cycle)(void* context), void* context,
                                   void (*after_last_cycle)(void* context) = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mecanumd
