#pragma once
// Wake-up latency statistics of the loop: p50/p99/max over the last second and
// since start, plus the coarse histogram of telemetry.hpp.
//
// Cheap on the loop: Record() is a few adds; percentiles are computed only
// when a 100 ms slice closes, from a fine fixed histogram (1 us bins up to
// 4096 us, 64 us bins up to ~69.6 ms, one overflow bin). The window is the
// difference between the running histogram and its snapshot of ten slices
// ago, so window figures lag by at most one slice. Percentiles are the lower
// edge of the bin (whole microseconds below 4096 us), the convention of
// cyclictest's histogram, so the two can be compared.

#include "core/loop/telemetry.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace mecanumd {

class LatencyStats {
 public:
  static constexpr std::size_t kFineBins = 4096;    ///< 1 us each
  static constexpr std::size_t kCoarseBins = 1024;  ///< 64 us each
  static constexpr std::size_t kCoarseWidthUs = 64;
  static constexpr std::size_t kBins = kFineBins + kCoarseBins + 1;
  static constexpr std::size_t kWindowSlices = 10;
  static constexpr double kSliceS = 0.1;

  LatencyStats() = default;

  /// Loop thread. Adds one wake-up latency (ns; negative counts as 0) at loop
  /// time `time_s` (non-decreasing). RT-safe; O(kBins) once per slice.
  void Record(std::int64_t latency_ns, double time_s);

  [[nodiscard]] const LatencySummary& window() const { return window_; }
  [[nodiscard]] const LatencySummary& total() const { return total_; }
  [[nodiscard]] const std::array<std::uint64_t, kLatencyBuckets>& histogram() const { return coarse_; }
  [[nodiscard]] std::uint64_t count() const { return count_; }
  /// Sum of every latency recorded since start (us), for the histogram's _sum.
  [[nodiscard]] double sum_us() const { return sum_us_; }
  /// The fine histogram since start (see BinOf / BinLowerUs).
  [[nodiscard]] const std::array<std::uint64_t, kBins>& bins() const { return running_; }

  /// Forces the percentiles to be recomputed now (e.g. at the end of a run).
  void Refresh();

  /// Bin of a latency and the bin's lower edge; exposed for tests.
  [[nodiscard]] static std::size_t BinOf(std::int64_t latency_ns);
  [[nodiscard]] static double BinLowerUs(std::size_t bin);

 private:
  void CloseSlice();
  // Percentiles of the running histogram and of (running - snapshot `oldest`).
  void Summarise(std::size_t oldest, double window_max_us);

  std::array<std::uint64_t, kBins> running_{};
  std::array<std::array<std::uint64_t, kBins>, kWindowSlices> snapshots_{};
  std::array<std::uint64_t, kWindowSlices> snapshot_counts_{};
  std::array<double, kWindowSlices> slice_max_us_{};
  std::size_t slice_index_{0};
  double slice_max_us_now_{0.0};
  double next_slice_s_{kSliceS};
  std::uint64_t count_{0};
  double sum_us_{0.0};
  double max_us_{0.0};
  std::array<std::uint64_t, kLatencyBuckets> coarse_{};
  LatencySummary window_;
  LatencySummary total_;
};

}  // namespace mecanumd
