#pragma once
// Single-writer seqlock for a trivially copyable snapshot (the telemetry).
//
// The writer never waits: it bumps the sequence to odd, stores the payload,
// and bumps it to even. Readers copy the payload and retry if the sequence was
// odd or changed meanwhile. The payload is stored as an array of
// std::atomic<uint64_t> words, so there is no data race in the C++ memory
// model (a plain memcpy seqlock is one, and ThreadSanitizer reports it).
//
// Ordering without standalone fences (which GCC's TSan does not support):
// the words are stored with release and loaded with acquire. If a reader
// loads any word of a newer store, that acquire synchronises with the
// word's release, so the writer's earlier odd sequence store is visible to
// the reader's second sequence load, and the reader retries. On x86 these
// are plain moves. (Boehm, "Can seqlocks get along with programming
// language memory models?", MSPC 2012.)

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <thread>
#include <type_traits>

namespace mecanumd {

template <typename T>
class SeqLock {
  static_assert(std::is_trivially_copyable_v<T>, "a seqlock payload must be trivially copyable");

 public:
  SeqLock() { Store(T{}); }
  explicit SeqLock(const T& initial) { Store(initial); }
  SeqLock(const SeqLock&) = delete;
  SeqLock& operator=(const SeqLock&) = delete;

  /// The single writer thread. Wait-free, no allocation.
  void Store(const T& value) {
    std::array<std::uint64_t, kWords> words{};
    std::memcpy(words.data(), &value, sizeof(T));
    const std::uint64_t seq = sequence_.load(std::memory_order_relaxed);
    sequence_.store(seq + 1, std::memory_order_relaxed);
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(words[i], std::memory_order_release);
    sequence_.store(seq + 2, std::memory_order_release);
  }

  /// Any thread but the writer. Returns a consistent copy; retries while the
  /// writer is mid-store, yielding now and then (never blocks the writer).
  /// No allocation.
  [[nodiscard]] T Load() const {
    std::array<std::uint64_t, kWords> words{};
    for (unsigned attempt = 1;; ++attempt) {
      // A writer preempted mid-store (loop at normal priority) must not be
      // starved by spinning readers on the same CPU.
      if (attempt % 64 == 0) std::this_thread::yield();
      const std::uint64_t before = sequence_.load(std::memory_order_acquire);
      if ((before & 1U) != 0) continue;
      for (std::size_t i = 0; i < kWords; ++i) words[i] = words_[i].load(std::memory_order_acquire);
      if (sequence_.load(std::memory_order_relaxed) == before) break;
    }
    T out;
    std::memcpy(static_cast<void*>(&out), words.data(), sizeof(T));
    return out;
  }

  /// Number of completed stores (for tests and statistics).
  [[nodiscard]] std::uint64_t version() const { return sequence_.load(std::memory_order_acquire) / 2; }

 private:
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);
  alignas(64) std::atomic<std::uint64_t> sequence_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace mecanumd
