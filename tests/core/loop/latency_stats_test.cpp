#include "core/loop/latency_stats.hpp"

#include <gtest/gtest.h>

namespace mecanumd {
namespace {

TEST(LatencyStats, BinsAreWholeMicrosecondsThenSixtyFourMicroseconds) {
  EXPECT_EQ(LatencyStats::BinOf(-5), 0U);
  EXPECT_EQ(LatencyStats::BinOf(999), 0U);
  EXPECT_EQ(LatencyStats::BinOf(1000), 1U);
  EXPECT_EQ(LatencyStats::BinOf(4'095'999), 4095U);
  EXPECT_EQ(LatencyStats::BinOf(4'096'000), 4096U);
  EXPECT_EQ(LatencyStats::BinOf(4'160'000), 4097U);
  EXPECT_EQ(LatencyStats::BinOf(1'000'000'000), LatencyStats::kBins - 1);
  EXPECT_EQ(LatencyStats::BinLowerUs(4097), 4160.0);
}

TEST(LatencyStats, PercentilesOfAKnownDistribution) {
  LatencyStats stats;
  // 1000 samples at 1 kHz: 1..1000 us, shuffled order does not matter.
  for (int i = 0; i < 1000; ++i) stats.Record(static_cast<std::int64_t>((i % 1000) + 1) * 1000 + 500, i * 1e-3);
  stats.Refresh();
  EXPECT_EQ(stats.total().p50_us, 500.0);
  EXPECT_EQ(stats.total().p99_us, 990.0);
  EXPECT_DOUBLE_EQ(stats.total().max_us, 1000.5);
  EXPECT_EQ(stats.count(), 1000U);
  EXPECT_EQ(stats.window().p50_us, 500.0);
}

TEST(LatencyStats, WindowForgetsWhatIsOlderThanOneSecond) {
  LatencyStats stats;
  double t = 0.0;
  for (int i = 0; i < 2000; ++i, t += 1e-3) stats.Record(900'000, t);  // 900 us for 2 s
  for (int i = 0; i < 2500; ++i, t += 1e-3) stats.Record(3'000, t);    // then 3 us for 2.5 s
  EXPECT_EQ(stats.window().p99_us, 3.0);
  EXPECT_EQ(stats.window().max_us, 3.0);
  EXPECT_EQ(stats.total().p50_us, 3.0);
  EXPECT_EQ(stats.total().p99_us, 900.0);
  EXPECT_EQ(stats.total().max_us, 900.0);
}

TEST(LatencyStats, CoarseHistogramUsesTheTelemetryBuckets) {
  LatencyStats stats;
  stats.Record(4'000, 0.0);       // [0, 5) us
  stats.Record(5'000, 0.001);     // [5, 10)
  stats.Record(250'000, 0.002);   // [200, 300)
  stats.Record(50'000'000, 0.003);  // >= 10000 us
  const auto& h = stats.histogram();
  EXPECT_EQ(h[0], 1U);
  EXPECT_EQ(h[1], 1U);
  EXPECT_EQ(h[9], 1U);
  EXPECT_EQ(h[kLatencyBuckets - 1], 1U);
  // The sum behind /metrics' histogram _sum: every latency, negative ones as 0.
  stats.Record(-3'000, 0.004);
  EXPECT_DOUBLE_EQ(stats.sum_us(), 4.0 + 5.0 + 250.0 + 50'000.0);
  EXPECT_EQ(stats.count(), 5U);
}

TEST(LatencyStats, EmptyStatsAreZero) {
  LatencyStats stats;
  stats.Refresh();
  EXPECT_EQ(stats.total().p99_us, 0.0);
  EXPECT_EQ(stats.window().max_us, 0.0);
}

}  // namespace
}  // namespace mecanumd
