#pragma once
// A planned trajectory sampled at the loop period: reference pose and world
// feedforward twist per sample, in storage allocated once (off the loop) with
// a fixed capacity. Filled off the loop, then only read: every const method
// is real-time safe (no allocation, no lock).

#include "core/kinematics/types.hpp"
#include "core/motion/path.hpp"
#include "core/motion/speed_profile.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>

namespace mecanumd::motion {

struct TrajectorySample {
  Pose2d pose_W;         ///< reference pose (theta continuous, not wrapped)
  WorldTwist twist_W;    ///< feedforward q_dot = q'(s) s_dot
  double progress{0.0};  ///< s / path length, 0..1
};

/// Samples per trajectory slot: 65536 = 65.5 s at 1 kHz.
inline constexpr std::size_t kDefaultTrajectoryCapacity = std::size_t{1} << 16;

class Trajectory {
 public:
  /// Allocates `capacity` samples once. Not RT.
  explicit Trajectory(std::size_t capacity = kDefaultTrajectoryCapacity);
  Trajectory(const Trajectory&) = delete;
  Trajectory& operator=(const Trajectory&) = delete;

  /// Off the loop: samples `profile` along `path` every `period_s` into this
  /// storage (no allocation). Throws MotionError "plan_too_long" when the
  /// duration needs more samples than the capacity.
  void Fill(const Path& path, const SpeedProfile& profile, double period_s);

  // ---- RT-safe reads ----
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  [[nodiscard]] double period_s() const { return period_s_; }
  [[nodiscard]] double duration_s() const { return duration_s_; }
  [[nodiscard]] const TrajectorySample& at(std::size_t i) const { return samples_[i]; }
  /// The reference at time t (s since the start), linear between samples,
  /// clamped to the first/last sample.
  [[nodiscard]] TrajectorySample Sample(double t_s) const;

 private:
  std::unique_ptr<TrajectorySample[]> samples_;
  std::size_t capacity_{0};
  std::size_t size_{0};
  double period_s_{0.0};
  double duration_s_{0.0};
};

}  // namespace mecanumd::motion
