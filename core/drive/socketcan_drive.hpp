#pragma once
// The SocketCAN backend: m real drives (ODrive CAN Simple or CANopen CiA 402
// profile velocity) on one Linux CAN interface, behind the drive seam.
//
// Lifecycle (see docs/socketcan.md):
//  - Configure() (off the loop): opens the interface; every node gets its
//    parameters (velocity mode, PDO mapping, drive-side watchdog) and must be
//    heard from; no motion.
//  - Activate() (off the loop): every node through its enable sequence
//    within startup_timeout_s; otherwise throws naming the wheel, its node,
//    its phase and last reported state. Start() = Configure() + Activate().
//    BeginActivate() instead starts the enable sequence and returns; Read()
//    and Write() on the loop run it (activating) until every node is enabled
//    (active) or startup_timeout_s passes (error: enable_timeout).
//  - On the loop: Read() drains received frames (never waits); Write() on
//    every divider-th loop cycle (loop.rate_hz / can_rate_hz) queues the
//    cycle's frames without blocking: a full TX queue is counted, never
//    retried; max_tx_failure_cycles in a row is a fault.
//  - Faults (heartbeat lost, drive error/EMCY, bus-off and error frames,
//    stale or impossible feedback, TX failures) latch per wheel; every wheel
//    is sent zero from the next CAN cycle on, whatever the loop commands.
//    ClearFaults() starts the reset (the enable sequence again) and returns
//    false; fault_reset_pending() stays true until every node is enabled
//    again (confirmed by a heartbeat after the reset) or reset_timeout_s.
//  - Stop() (off the loop, the deactivate step): zero, wait for standstill
//    or half the timeout, disable, wait for confirmation.

#include "core/config/robot_config.hpp"
#include "core/drive/can/can_node.hpp"
#include "core/drive/can/can_socket.hpp"
#include "core/drive/drive.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace mecanumd {

/// Counters of the CAN I/O (any thread may read them).
struct CanCounters {
  std::atomic<std::uint64_t> tx_frames{0};
  std::atomic<std::uint64_t> tx_queue_full{0};  ///< ENOBUFS / EAGAIN: dropped, not retried
  std::atomic<std::uint64_t> tx_errors{0};
  std::atomic<std::uint64_t> rx_frames{0};
  std::atomic<std::uint64_t> rx_errors{0};
  std::atomic<std::uint64_t> error_frames{0};
  std::atomic<std::uint64_t> bus_off{0};
  std::atomic<std::uint64_t> can_cycles{0};
};

class SocketCanDrive final : public Drive {
 public:
  /// Off the loop, before Start(): the time source and the wait between
  /// off-loop CAN cycles. Tests step simulated nodes in `wait`; the default
  /// is the steady clock and a wait for the next CAN period (woken early by
  /// received frames).
  struct OffLoopHooks {
    std::function<double()> now_s;
    std::function<void(double now_s)> wait;
  };

  /// Validated config (wheel names, limits and /drive/socketcan). `socket`:
  /// an already open frame socket (tests: a socketpair end); empty = open
  /// settings.interface in Configure(). Throws std::invalid_argument. Not RT.
  SocketCanDrive(const RobotConfig& config, can::CanSocket socket = {}, OffLoopHooks hooks = {});
  ~SocketCanDrive() override;

  [[nodiscard]] std::string_view kind() const override { return "socketcan"; }
  void Configure() override;
  void Activate() override;
  void BeginActivate() override;
  [[nodiscard]] DriveLifecycle lifecycle() const override { return lifecycle_.load(std::memory_order_acquire); }
  void ReadBusCounters(DriveBusCounters& out) const override;
  DriveStatus Write(const WheelVector& command_rad_s, double time_s, double period_s) override;
  DriveStatus Read(DriveFeedback& feedback, double time_s, double period_s) override;
  bool ClearFaults() override;
  bool Deactivate(std::chrono::milliseconds timeout) override;
  [[nodiscard]] bool fault_reset_pending() const override { return reset_pending_.load(std::memory_order_acquire); }
  [[nodiscard]] bool reports_positions() const override { return true; }

  // ---- inspection (tests, logs) ----
  [[nodiscard]] std::size_t wheel_count() const { return wheel_count_; }
  [[nodiscard]] const can::CanNode& node(std::size_t wheel) const { return *nodes_[wheel]; }
  [[nodiscard]] const CanCounters& counters() const { return counters_; }
  [[nodiscard]] int divider() const { return divider_; }
  /// Node time at loop time `time_s` (what simulated nodes stepped in lockstep use).
  [[nodiscard]] double NodeTime(double loop_time_s) const { return time_base_s_ + loop_time_s; }
  /// "wheel \"fl\" (node 3): heartbeat_lost" for the first faulty wheel, "" if none. Not RT.
  [[nodiscard]] std::string FaultSummary() const;

 private:
  void RunCanCycle(double now_s, const double* command_rad_s);
  void Drain(double now_s);
  void CheckTimeouts(double now_s);
  void HandleErrorFrame(const can::Frame& f, double now_s);
  void ForceAll(can::NodeFault fault, double now_s);
  void FillInactive(DriveFeedback& feedback) const;
  bool SendFrame(const can::Frame& f);
  [[nodiscard]] double OffLoopNow() const;
  void OffLoopWait(double now_s);
  /// Runs off-loop CAN cycles until `done()` or `timeout_s`; returns done().
  bool RunOffLoopUntil(const std::function<bool()>& done, double timeout_s, bool stop_on_fault);
  [[nodiscard]] std::string Describe(std::size_t wheel) const;
  [[nodiscard]] bool AllIn(can::NodePhase phase) const;
  /// The wheel start-up names when it fails: the first faulted, else the first not in `phase`.
  [[nodiscard]] std::size_t FirstNotIn(can::NodePhase phase) const;
  [[nodiscard]] bool AnyFault() const;

  SocketCanSettings settings_;
  std::vector<std::string> wheel_names_;
  std::size_t wheel_count_{0};
  int divider_{1};
  double can_period_s_{0.01};
  can::CanSocket socket_;
  OffLoopHooks hooks_;
  std::array<std::unique_ptr<can::CanNode>, kMaxWheels> nodes_{};
  CanCounters counters_;

  // Loop thread (or the off-loop phases, never both at once).
  std::array<double, kMaxWheels> command_rad_s_{};
  std::array<DriveFault, kMaxWheels> reset_fault_{};  // reported while a reset runs
  std::uint64_t loop_cycle_{0};
  std::uint64_t sent_cycle_{~0ULL};
  int tx_failure_cycles_{0};
  bool cycle_tx_failed_{false};
  double time_base_s_{0.0};
  double last_now_s_{0.0};
  double next_controller_heartbeat_s_{0.0};
  double reset_started_s_{0.0};
  bool active_{false};
  bool activating_{false};  // BeginActivate: the loop runs the enable sequence
  double activate_started_s_{0.0};
  std::atomic<DriveLifecycle> lifecycle_{DriveLifecycle::kUnconfigured};
  std::atomic<bool> reset_pending_{false};
};

}  // namespace mecanumd
