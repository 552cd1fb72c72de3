#pragma once
// Bounded single-producer single-consumer ring for loop events. The producer
// (the loop) never waits: when the ring is full the event is dropped and
// counted, so a stalled logger cannot slow the loop down.

#include "core/loop/mpsc_queue.hpp"  // kCacheLineBytes

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <type_traits>

namespace mecanumd {

template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "T crosses threads by copy");

 public:
  SpscRing() = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  [[nodiscard]] static constexpr std::size_t capacity() { return Capacity; }

  /// Producer thread only. Returns false and counts a drop when full.
  /// Wait-free, no allocation.
  bool TryPush(const T& value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) >= Capacity) {
      dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
      return false;
    }
    slots_[tail & kMask] = value;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Consumer thread only. Wait-free, no allocation.
  [[nodiscard]] std::optional<T> TryPop() {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return std::nullopt;
    T out = slots_[head & kMask];
    head_.store(head + 1, std::memory_order_release);
    return out;
  }

  /// Any thread: values dropped because the ring was full.
  [[nodiscard]] std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::size_t kMask = Capacity - 1;
  std::array<T, Capacity> slots_{};
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};  // written by the producer
  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};  // written by the consumer
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace mecanumd
