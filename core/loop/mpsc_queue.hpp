#pragma once
// Bounded lock-free queue for commands: many producers (server threads), one
// consumer (the loop). Dmitry Vyukov's bounded MPMC array queue: each slot
// carries a sequence number that says whose turn it is, so producers claim a
// slot with one CAS on the tail and publish it with one release store; the
// consumer never waits for a producer that has not finished (it just sees
// "empty" for that slot until the producer publishes).
//
// Used here with a single consumer, but the algorithm is MPMC-safe.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <optional>
#include <type_traits>

namespace mecanumd {

inline constexpr std::size_t kCacheLineBytes = 64;

template <typename T, std::size_t Capacity>
class BoundedMpscQueue {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "T crosses threads by copy");

 public:
  BoundedMpscQueue() {
    for (std::size_t i = 0; i < Capacity; ++i) cells_[i].sequence.store(i, std::memory_order_relaxed);
  }
  BoundedMpscQueue(const BoundedMpscQueue&) = delete;
  BoundedMpscQueue& operator=(const BoundedMpscQueue&) = delete;

  [[nodiscard]] static constexpr std::size_t capacity() { return Capacity; }

  /// Any thread. Copies `value` in; returns false (and changes nothing) when
  /// the queue is full. Lock-free, never blocks, no allocation.
  [[nodiscard]] bool TryPush(const T& value) {
    std::size_t pos = tail_.load(std::memory_order_relaxed);
    for (;;) {
      Cell& cell = cells_[pos & kMask];
      const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
      const auto diff = static_cast<std::intptr_t>(seq) - static_cast<std::intptr_t>(pos);
      if (diff == 0) {
        if (tail_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
          cell.value = value;
          cell.sequence.store(pos + 1, std::memory_order_release);
          return true;
        }
      } else if (diff < 0) {
        return false;  // the slot still holds an unconsumed value: full
      } else {
        pos = tail_.load(std::memory_order_relaxed);
      }
    }
  }

  /// Consumer thread. Copies the oldest value out into `out`; returns false
  /// when empty. Lock-free, never blocks, no allocation.
  [[nodiscard]] bool TryPop(T& out) {
    std::size_t pos = head_.load(std::memory_order_relaxed);
    for (;;) {
      Cell& cell = cells_[pos & kMask];
      const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
      const auto diff = static_cast<std::intptr_t>(seq) - static_cast<std::intptr_t>(pos + 1);
      if (diff == 0) {
        if (head_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
          out = cell.value;
          cell.sequence.store(pos + Capacity, std::memory_order_release);
          return true;
        }
      } else if (diff < 0) {
        return false;  // empty (or the producer of this slot has not published yet)
      } else {
        pos = head_.load(std::memory_order_relaxed);
      }
    }
  }

  /// Convenience for non-RT callers and tests.
  [[nodiscard]] std::optional<T> TryPop() {
    T out{};
    if (!TryPop(out)) return std::nullopt;
    return out;
  }

 private:
  static constexpr std::size_t kMask = Capacity - 1;
  struct Cell {
    std::atomic<std::size_t> sequence{0};
    T value{};
  };
  alignas(kCacheLineBytes) std::array<Cell, Capacity> cells_{};
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};  // producers
  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};  // consumer
};

}  // namespace mecanumd
