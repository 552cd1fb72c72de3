#pragma once
// The simulated drive: the default backend and the test double of the loop.
//
// Per wheel: a first-order velocity response to the commanded speed (time
// constant tau) with the motor's own acceleration ceiling, the position
// integrated from the speed, optional encoder quantization (the measured
// position is a whole number of counts and the measured speed its difference
// quotient) and seeded Gaussian speed noise. Time advances only through
// Read(time, period): the simulator steps with the loop, never with its own
// clock, so stepping-mode runs are exact and deterministic.
//
// Fault injection (tests, any thread): InjectFault() makes a wheel stall
// (it stays at 0 while commanded; reported kStalled after the detection
// time), freezes its encoder (the measured position stops; reported
// kEncoderFrozen after the detection time), or raises a drive error
// (reported at the next Read). Reported faults latch until ClearFaults().
// Scripted faults (SimDriveSettings::faults, /drive/sim/faults in the config)
// go through the same injection, once each, at the first Read whose time_s
// reaches their at_s.
//
// Lifecycle: Configure() checks nothing further (the constructor validated
// the settings); the enable takes enable_delay_s: Activate() (off the loop)
// sleeps that long, or refuses at once when it exceeds activate_timeout_s;
// BeginActivate() counts it down in Read() time, so a stepping-mode loop sees
// "activating" and then "active", or "error" with every wheel reported
// kDriveError / "enable_timeout" when the delay exceeds the timeout. A
// ClearFaults() after such a failure starts the activation again (resetting).
//
// Inverted wheels (SimDriveSettings::inverted_wheels): the motor of such a
// wheel turns the wrong way, as with swapped motor leads: the wheel (and so
// its measured speed and position) moves at minus the commanded speed.

#include "core/config/robot_config.hpp"
#include "core/drive/drive.hpp"

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace mecanumd {

/// Test-facing knobs that are not part of the config file.
struct SimFaultSettings {
  double detection_s{0.1};             ///< commanded but not moving this long -> fault reported
  double moving_threshold_rad_s{0.5};  ///< |command| above this counts as "commanded to move"
};

class SimDrive final : public Drive {
 public:
  /// `wheel_count` in [1, kMaxWheels]; throws std::invalid_argument otherwise
  /// or for a negative time constant, acceleration or noise, or a scripted
  /// fault on a wheel beyond `wheel_count` or at a negative time, or an
  /// inverted wheel beyond `wheel_count`. Not RT.
  SimDrive(const SimDriveSettings& settings, std::size_t wheel_count, SimFaultSettings faults = {});

  [[nodiscard]] std::string_view kind() const override { return "sim"; }
  void Configure() override;
  void Activate() override;
  void BeginActivate() override;
  [[nodiscard]] DriveLifecycle lifecycle() const override { return lifecycle_.load(std::memory_order_acquire); }
  [[nodiscard]] bool fault_reset_pending() const override { return lifecycle() == DriveLifecycle::kResetting; }
  /// Stores the command (zero-order hold until the next Read). RT-safe.
  DriveStatus Write(const WheelVector& command_rad_s, double time_s, double period_s) override;
  /// Advances the simulation by `period_s` and returns the measurement. RT-safe.
  DriveStatus Read(DriveFeedback& feedback, double time_s, double period_s) override;
  /// Clears every fault that was not injected with persistent = true. RT-safe.
  bool ClearFaults() override;
  /// Commands zero and deactivates; the simulator confirms at once.
  bool Deactivate(std::chrono::milliseconds timeout) override;

  /// Any thread (lock-free): injects a fault on one wheel. kNone removes the
  /// injected fault (a fault already reported stays latched until ClearFaults).
  void InjectFault(WheelIndex wheel, DriveFault fault, bool persistent = false);
  /// Any thread (lock-free): makes a wheel report wrong feedback (NaN or an
  /// impossible value) from the next Read on; the simulator itself reports no
  /// fault, so only the loop's feedback check can catch it. kNone removes it;
  /// ClearFaults() removes it unless persistent.
  void InjectFeedbackCorruption(WheelIndex wheel, SimFeedbackCorruption corruption, bool persistent = false);

  [[nodiscard]] std::size_t wheel_count() const { return wheel_count_; }
  [[nodiscard]] bool active() const { return active_.load(std::memory_order_acquire); }

 private:
  [[nodiscard]] double NextGaussian();
  [[nodiscard]] bool AnyReportedFault() const;
  void InjectScriptedFaults(double time_s);

  SimDriveSettings settings_;
  SimFaultSettings fault_settings_;
  std::size_t wheel_count_{0};
  double encoder_step_rad_{0.0};  // 0: no quantization
  std::atomic<bool> active_{false};
  std::atomic<DriveLifecycle> lifecycle_{DriveLifecycle::kUnconfigured};
  double activating_s_{0.0};     // loop time spent activating (BeginActivate)
  bool activation_failed_{false};

  // Loop thread only.
  std::array<double, kMaxWheels> command_rad_s_{};
  std::array<double, kMaxWheels> speed_rad_s_{};       // true wheel speed
  std::array<double, kMaxWheels> position_rad_{};      // true wheel angle
  std::array<double, kMaxWheels> encoder_rad_{};       // what the encoder sees (frozen or not)
  std::array<double, kMaxWheels> measured_position_rad_{};
  std::array<double, kMaxWheels> not_moving_s_{};
  std::array<DriveFault, kMaxWheels> reported_{};
  std::array<double, kMaxWheels> direction_{};  // +1, or -1 for an inverted wheel
  std::uint64_t rng_state_{0};
  std::vector<SimScriptedFault> scripted_;  // sorted by at_s; built at construction
  std::size_t next_scripted_{0};            // first scripted fault not yet injected

  // Written by InjectFault (any thread), read by the loop.
  std::array<std::atomic<DriveFault>, kMaxWheels> injected_{};
  std::array<std::atomic<bool>, kMaxWheels> persistent_{};
  std::array<std::atomic<SimFeedbackCorruption>, kMaxWheels> corrupted_{};
  std::array<std::atomic<bool>, kMaxWheels> corruption_persistent_{};
};

}  // namespace mecanumd
