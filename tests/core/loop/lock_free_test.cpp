// The lock-free structures crossing the loop's thread boundary: the bounded
// MPSC command queue, the telemetry seqlock and the SPSC event ring.

#include "core/loop/mpsc_queue.hpp"
#include "core/loop/seqlock.hpp"
#include "core/loop/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace mecanumd {
namespace {

struct Item {
  std::uint32_t producer{0};
  std::uint32_t index{0};
};

TEST(BoundedMpscQueue, FullQueueRefusesAndKeepsItsContents) {
  BoundedMpscQueue<Item, 8> queue;
  for (std::uint32_t i = 0; i < 8; ++i) EXPECT_TRUE(queue.TryPush(Item{0, i}));
  EXPECT_FALSE(queue.TryPush(Item{0, 99}));
  for (std::uint32_t i = 0; i < 8; ++i) {
    const auto item = queue.TryPop();
    ASSERT_TRUE(item.has_value());
    EXPECT_EQ(item->index, i);
  }
  EXPECT_FALSE(queue.TryPop().has_value());
}

TEST(BoundedMpscQueue, WrapsAroundManyTimesInFifoOrder) {
  BoundedMpscQueue<Item, 4> queue;
  std::uint32_t next_out = 0;
  for (std::uint32_t i = 0; i < 1000; ++i) {
    ASSERT_TRUE(queue.TryPush(Item{0, i}));
    if (i % 3 == 2) {
      while (const auto item = queue.TryPop()) ASSERT_EQ(item->index, next_out++);
    }
  }
  while (const auto item = queue.TryPop()) ASSERT_EQ(item->index, next_out++);
  EXPECT_EQ(next_out, 1000U);
}

TEST(BoundedMpscQueue, ManyProducersLoseNothingAndKeepEachProducersOrder) {
  constexpr std::uint32_t kProducers = 4;
  constexpr std::uint32_t kPerProducer = 20000;
  BoundedMpscQueue<Item, 64> queue;
  std::atomic<std::uint64_t> refused{0};
  std::vector<std::thread> producers;
  for (std::uint32_t p = 0; p < kProducers; ++p) {
    producers.emplace_back([&queue, &refused, p] {
      for (std::uint32_t i = 0; i < kPerProducer; ++i) {
        while (!queue.TryPush(Item{p, i})) {
          refused.fetch_add(1, std::memory_order_relaxed);
          std::this_thread::yield();
        }
      }
    });
  }
  std::array<std::uint32_t, kProducers> next{};
  std::uint64_t received = 0;
  bool in_order = true;
  while (received < std::uint64_t{kProducers} * kPerProducer) {
    Item item;
    if (queue.TryPop(item)) {
      in_order = in_order && item.index == next[item.producer];
      next[item.producer] = item.index + 1;
      ++received;
    } else {
      std::this_thread::yield();
    }
  }
  for (auto& t : producers) t.join();
  EXPECT_TRUE(in_order);
  for (std::uint32_t p = 0; p < kProducers; ++p) EXPECT_EQ(next[p], kPerProducer);
  EXPECT_FALSE(queue.TryPop().has_value());
}

// A payload whose fields must agree: a torn read breaks the invariant.
struct Checked {
  std::uint64_t value{0};
  std::array<double, 20> copies{};
  std::uint64_t complement{~std::uint64_t{0}};
  std::uint8_t small{0};
};

TEST(SeqLock, ReadersNeverSeeATornSnapshotAndVersionsOnlyGrow) {
  SeqLock<Checked> lock;
  std::atomic<bool> done{false};
  constexpr std::uint64_t kWrites = 200000;
  std::thread writer([&] {
    for (std::uint64_t v = 1; v <= kWrites; ++v) {
      Checked c;
      c.value = v;
      c.copies.fill(static_cast<double>(v));
      c.complement = ~v;
      c.small = static_cast<std::uint8_t>(v);
      lock.Store(c);
    }
    done.store(true);
  });
  std::atomic<std::uint64_t> bad{0};
  std::atomic<std::uint64_t> reads{0};
  std::vector<std::thread> readers;
  for (int r = 0; r < 2; ++r) {
    readers.emplace_back([&] {
      std::uint64_t last = 0;
      while (!done.load()) {
        const Checked c = lock.Load();
        bool ok = c.complement == ~c.value && c.small == static_cast<std::uint8_t>(c.value) && c.value >= last;
        for (double d : c.copies) ok = ok && d == static_cast<double>(c.value);
        if (!ok) bad.fetch_add(1);
        last = c.value;
        reads.fetch_add(1);
      }
    });
  }
  writer.join();
  for (auto& t : readers) t.join();
  EXPECT_EQ(bad.load(), 0U);
  EXPECT_GT(reads.load(), 0U);
  EXPECT_EQ(lock.Load().value, kWrites);
  EXPECT_EQ(lock.version(), kWrites + 1);  // + the initial store
}

TEST(SpscRing, FullRingDropsAndCountsWithoutOverwriting) {
  SpscRing<Item, 4> ring;
  for (std::uint32_t i = 0; i < 4; ++i) EXPECT_TRUE(ring.TryPush(Item{0, i}));
  EXPECT_FALSE(ring.TryPush(Item{0, 4}));
  EXPECT_FALSE(ring.TryPush(Item{0, 5}));
  EXPECT_EQ(ring.dropped(), 2U);
  for (std::uint32_t i = 0; i < 4; ++i) EXPECT_EQ(ring.TryPop()->index, i);
  EXPECT_FALSE(ring.TryPop().has_value());
  EXPECT_TRUE(ring.TryPush(Item{0, 6}));
  EXPECT_EQ(ring.TryPop()->index, 6U);
}

TEST(SpscRing, ConcurrentProducerAndConsumerAccountForEveryValue) {
  SpscRing<Item, 64> ring;
  constexpr std::uint32_t kValues = 200000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < kValues; ++i) ring.TryPush(Item{0, i});
    done.store(true);
  });
  std::uint64_t received = 0;
  std::int64_t last = -1;
  bool increasing = true;
  for (;;) {
    const auto item = ring.TryPop();
    if (item) {
      increasing = increasing && static_cast<std::int64_t>(item->index) > last;
      last = item->index;
      ++received;
    } else if (done.load()) {
      if (!ring.TryPop().has_value()) break;
      ++received;
    }
  }
  producer.join();
  EXPECT_TRUE(increasing);
  EXPECT_EQ(received + ring.dropped(), kValues);
}

}  // namespace
}  // namespace mecanumd
