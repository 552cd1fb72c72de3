#pragma once
// A fixed set of trajectory slots, allocated once: the server fills a free
// slot off the loop and hands the loop a pointer to it in a kPlan command;
// the loop only reads it. A slot is reused only when the telemetry shows the
// loop has handled its command and no longer tracks it, so the loop never
// sees storage change under it and never allocates or frees one.
//
// Server threads only (the loop never calls this); a mutex guards the
// bookkeeping. Callers that plan concurrently must serialise Acquire and the
// TrySubmit that follows (CommandService holds its planning mutex over both),
// so plan ids reach the loop in increasing order.

#include "core/loop/telemetry.hpp"
#include "core/motion/trajectory.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

namespace mecanumd {

inline constexpr std::size_t kTrajectorySlots = 3;

class TrajectoryPool {
 public:
  TrajectoryPool(std::size_t slots, std::size_t capacity_samples);

  struct Lease {
    motion::Trajectory* trajectory{nullptr};
    std::uint64_t plan_id{0};
    std::size_t slot{0};
  };

  /// A slot the loop has released (judged from `telemetry`), with the next
  /// plan id; nullopt when every slot is still referenced.
  [[nodiscard]] std::optional<Lease> Acquire(const Telemetry& telemetry);
  /// The command of `lease` never reached the loop: the slot is free at once.
  void Abandon(const Lease& lease);

  [[nodiscard]] std::size_t capacity_samples() const { return capacity_; }
  [[nodiscard]] std::size_t slot_count() const { return slots_.size(); }

 private:
  struct Slot {
    std::unique_ptr<motion::Trajectory> trajectory;
    std::uint64_t plan_id{0};  // 0: never handed to the loop
  };
  std::mutex mutex_;
  std::vector<Slot> slots_;
  std::size_t capacity_{0};
  std::uint64_t next_id_{1};
};

}  // namespace mecanumd
