#include "core/drive/sim_drive.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>

namespace mecanumd {
namespace {

// splitmix64 (Steele, Lea, Flood 2014): tiny, seedable, no allocation.
std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double UniformOpen01(std::uint64_t& state) {
  // 53 random bits, shifted away from 0 so log() is finite.
  return (static_cast<double>(SplitMix64(state) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

}  // namespace

SimDrive::SimDrive(const SimDriveSettings& settings, std::size_t wheel_count, SimFaultSettings faults)
    : settings_(settings), fault_settings_(faults), wheel_count_(wheel_count), rng_state_(settings.seed) {
  if (wheel_count < 1 || wheel_count > kMaxWheels) {
    throw std::invalid_argument("SimDrive: wheel count must be between 1 and " + std::to_string(kMaxWheels) +
                                " (got " + std::to_string(wheel_count) + ")");
  }
  if (!(settings.time_constant_s >= 0.0) || !(settings.max_accel_rad_s2 > 0.0) || !(settings.noise_rad_s >= 0.0) ||
      settings.encoder_counts_per_rev < 0) {
    throw std::invalid_argument(
        "SimDrive: time_constant_s >= 0, max_accel_rad_s2 > 0, noise_rad_s >= 0 and encoder_counts_per_rev >= 0 "
        "are required");
  }
  if (settings.encoder_counts_per_rev > 0) {
    encoder_step_rad_ = 2.0 * std::numbers::pi / settings.encoder_counts_per_rev;
  }
  for (const SimScriptedFault& f : settings.faults) {
    if (f.wheel.value >= wheel_count || !(f.at_s >= 0.0) || (f.fault == DriveFault::kNone && f.corruption == SimFeedbackCorruption::kNone)) {
      throw std::invalid_argument("SimDrive: a scripted fault needs a wheel below the wheel count, a fault and at_s >= 0");
    }
  }
  direction_.fill(1.0);
  for (const WheelIndex w : settings.inverted_wheels) {
    if (w.value >= wheel_count) throw std::invalid_argument("SimDrive: an inverted wheel must be below the wheel count");
    direction_[w.value] = -1.0;
  }
  settings_.inverted_wheels.clear();  // direction_ is what the loop uses
  scripted_ = settings.faults;
  std::stable_sort(scripted_.begin(), scripted_.end(),
                   [](const SimScriptedFault& a, const SimScriptedFault& b) { return a.at_s < b.at_s; });
  settings_.faults.clear();  // scripted_ is the copy the loop uses
  for (std::size_t i = 0; i < kMaxWheels; ++i) {
    injected_[i].store(DriveFault::kNone, std::memory_order_relaxed);
    persistent_[i].store(false, std::memory_order_relaxed);
  }
}

void SimDrive::Configure() {
  command_rad_s_.fill(0.0);
  lifecycle_.store(DriveLifecycle::kInactive, std::memory_order_release);
}

void SimDrive::Activate() {
  if (lifecycle() == DriveLifecycle::kUnconfigured) throw std::logic_error("SimDrive::Activate: Configure() first");
  if (settings_.enable_delay_s > settings_.activate_timeout_s) {
    throw std::runtime_error("sim drive: every wheel still enabling after activate_timeout_s = " +
                             std::to_string(settings_.activate_timeout_s) + " s (enable_delay_s = " +
                             std::to_string(settings_.enable_delay_s) + " s)");
  }
  // Off the loop, before it runs: a slow enable is a slow start.
  if (settings_.enable_delay_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(settings_.enable_delay_s));
  command_rad_s_.fill(0.0);
  activation_failed_ = false;
  active_.store(true, std::memory_order_release);
  lifecycle_.store(DriveLifecycle::kActive, std::memory_order_release);
}

void SimDrive::BeginActivate() {
  command_rad_s_.fill(0.0);
  activating_s_ = 0.0;
  activation_failed_ = false;
  active_.store(false, std::memory_order_release);
  lifecycle_.store(DriveLifecycle::kActivating, std::memory_order_release);
}

DriveStatus SimDrive::Write(const WheelVector& command_rad_s, double /*time_s*/, double /*period_s*/) {
  if (!active_.load(std::memory_order_acquire)) return DriveStatus::kInactive;
  const auto n = std::min<std::size_t>(wheel_count_, static_cast<std::size_t>(command_rad_s.size()));
  for (std::size_t i = 0; i < n; ++i) command_rad_s_[i] = command_rad_s[static_cast<Eigen::Index>(i)];
  return AnyReportedFault() ? DriveStatus::kFault : DriveStatus::kOk;
}

DriveStatus SimDrive::Read(DriveFeedback& feedback, double time_s, double period_s) {
  InjectScriptedFaults(time_s);
  feedback.wheel_count = static_cast<std::uint8_t>(wheel_count_);
  const double dt = period_s > 0.0 ? period_s : 0.0;
  // The non-blocking activation (BeginActivate, or a reset after it failed).
  const DriveLifecycle state = lifecycle();
  if (state == DriveLifecycle::kActivating || state == DriveLifecycle::kResetting) {
    activating_s_ += dt;
    if (settings_.enable_delay_s > settings_.activate_timeout_s) {
      if (activating_s_ > settings_.activate_timeout_s) {
        activation_failed_ = true;
        lifecycle_.store(DriveLifecycle::kError, std::memory_order_release);
      }
    } else if (activating_s_ >= settings_.enable_delay_s) {
      active_.store(true, std::memory_order_release);
      lifecycle_.store(DriveLifecycle::kActive, std::memory_order_release);
    }
  }
  const bool active = active_.load(std::memory_order_acquire);
  // Exact step response of the first-order lag over dt (no Euler error).
  const double alpha =
      settings_.time_constant_s > 0.0 ? 1.0 - std::exp(-dt / settings_.time_constant_s) : 1.0;
  const double max_step = settings_.max_accel_rad_s2 * dt;
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    const DriveFault injected = injected_[i].load(std::memory_order_acquire);
    const double target = active ? direction_[i] * command_rad_s_[i] : 0.0;
    if (injected == DriveFault::kStalled) {
      speed_rad_s_[i] = 0.0;  // the wheel is blocked
    } else {
      speed_rad_s_[i] += std::clamp((target - speed_rad_s_[i]) * alpha, -max_step, max_step);
    }
    position_rad_[i] += speed_rad_s_[i] * dt;
    if (injected != DriveFault::kEncoderFrozen) encoder_rad_[i] = position_rad_[i];

    const double previous = measured_position_rad_[i];
    measured_position_rad_[i] =
        encoder_step_rad_ > 0.0 ? std::floor(encoder_rad_[i] / encoder_step_rad_) * encoder_step_rad_ : encoder_rad_[i];
    double measured_speed = speed_rad_s_[i];
    if ((encoder_step_rad_ > 0.0 || injected == DriveFault::kEncoderFrozen) && dt > 0.0) {
      measured_speed = (measured_position_rad_[i] - previous) / dt;
    }
    if (settings_.noise_rad_s > 0.0) measured_speed += settings_.noise_rad_s * NextGaussian();

    // Fault detection, as a drive would do it: a drive error at once; a wheel
    // commanded to move whose feedback does not move, after detection_s.
    if (injected == DriveFault::kDriveError) {
      reported_[i] = DriveFault::kDriveError;
    } else if ((injected == DriveFault::kStalled || injected == DriveFault::kEncoderFrozen) &&
               std::abs(command_rad_s_[i]) > fault_settings_.moving_threshold_rad_s) {
      not_moving_s_[i] += dt;
      if (not_moving_s_[i] >= fault_settings_.detection_s && reported_[i] == DriveFault::kNone) {
        reported_[i] = injected;
      }
    } else {
      not_moving_s_[i] = 0.0;
    }

    feedback.speed_rad_s[i] = measured_speed;
    feedback.position_rad[i] = measured_position_rad_[i];
    feedback.fault[i] = reported_[i];
    switch (corrupted_[i].load(std::memory_order_acquire)) {
      case SimFeedbackCorruption::kNone: break;
      case SimFeedbackCorruption::kNanSpeed: feedback.speed_rad_s[i] = std::numeric_limits<double>::quiet_NaN(); break;
      case SimFeedbackCorruption::kImpossibleSpeed: feedback.speed_rad_s[i] = 1e6; break;
      case SimFeedbackCorruption::kNanPosition: feedback.position_rad[i] = std::numeric_limits<double>::quiet_NaN(); break;
    }
  }
  for (std::size_t i = wheel_count_; i < kMaxWheels; ++i) {
    feedback.speed_rad_s[i] = 0.0;
    feedback.position_rad[i] = 0.0;
    feedback.fault[i] = DriveFault::kNone;
  }
  if (activation_failed_) {
    const bool resetting = lifecycle() == DriveLifecycle::kResetting;
    for (std::size_t i = 0; i < wheel_count_; ++i) {
      feedback.fault[i] = resetting ? DriveFault::kNone : DriveFault::kDriveError;
      feedback.fault_detail[i] = resetting ? nullptr : "enable_timeout";
    }
    return resetting ? DriveStatus::kInactive : DriveStatus::kFault;
  }
  for (std::size_t i = 0; i < kMaxWheels; ++i) feedback.fault_detail[i] = nullptr;
  if (!active) return DriveStatus::kInactive;
  const bool fault = AnyReportedFault();
  const DriveLifecycle now = lifecycle();
  if (fault && now == DriveLifecycle::kActive) lifecycle_.store(DriveLifecycle::kError, std::memory_order_release);
  if (!fault && now == DriveLifecycle::kError) lifecycle_.store(DriveLifecycle::kActive, std::memory_order_release);
  return fault ? DriveStatus::kFault : DriveStatus::kOk;
}

bool SimDrive::ClearFaults() {
  if (activation_failed_) {
    // The enable did not finish: run it again (the reset completes or fails in Read).
    activating_s_ = 0.0;
    lifecycle_.store(DriveLifecycle::kResetting, std::memory_order_release);
    return false;
  }
  bool clear = true;
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (!corruption_persistent_[i].load(std::memory_order_acquire)) {
      corrupted_[i].store(SimFeedbackCorruption::kNone, std::memory_order_release);
    }
    DriveFault injected = injected_[i].load(std::memory_order_acquire);
    if (injected != DriveFault::kNone && !persistent_[i].load(std::memory_order_acquire)) {
      // Only clear what we saw; a fault injected concurrently survives.
      injected_[i].compare_exchange_strong(injected, DriveFault::kNone, std::memory_order_acq_rel);
      injected = injected_[i].load(std::memory_order_acquire);
    }
    if (injected == DriveFault::kNone) {
      reported_[i] = DriveFault::kNone;
      not_moving_s_[i] = 0.0;
    } else {
      clear = false;
    }
  }
  return clear;
}

bool SimDrive::Deactivate(std::chrono::milliseconds /*timeout*/) {
  active_.store(false, std::memory_order_release);
  if (lifecycle() != DriveLifecycle::kUnconfigured) lifecycle_.store(DriveLifecycle::kInactive, std::memory_order_release);
  command_rad_s_.fill(0.0);
  speed_rad_s_.fill(0.0);
  return true;
}

void SimDrive::InjectFault(WheelIndex wheel, DriveFault fault, bool persistent) {
  if (wheel.value >= wheel_count_) return;
  persistent_[wheel.value].store(persistent, std::memory_order_release);
  injected_[wheel.value].store(fault, std::memory_order_release);
}

void SimDrive::InjectFeedbackCorruption(WheelIndex wheel, SimFeedbackCorruption corruption, bool persistent) {
  if (wheel.value >= wheel_count_) return;
  corruption_persistent_[wheel.value].store(persistent, std::memory_order_release);
  corrupted_[wheel.value].store(corruption, std::memory_order_release);
}

void SimDrive::InjectScriptedFaults(double time_s) {
  // No allocation: scripted_ was built at construction; only the cursor moves.
  while (next_scripted_ < scripted_.size() && scripted_[next_scripted_].at_s <= time_s) {
    const SimScriptedFault& f = scripted_[next_scripted_++];
    if (f.corruption != SimFeedbackCorruption::kNone) {
      InjectFeedbackCorruption(f.wheel, f.corruption, f.persistent);
    } else {
      InjectFault(f.wheel, f.fault, f.persistent);
    }
  }
}

double SimDrive::NextGaussian() {
  // Box-Muller; one of the pair is enough here.
  const double u1 = UniformOpen01(rng_state_);
  const double u2 = UniformOpen01(rng_state_);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

bool SimDrive::AnyReportedFault() const {
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (reported_[i] != DriveFault::kNone) return true;
  }
  return false;
}

}  // namespace mecanumd
