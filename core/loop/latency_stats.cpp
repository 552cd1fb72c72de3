#include "core/loop/latency_stats.hpp"

#include <algorithm>

namespace mecanumd {

std::size_t LatencyStats::BinOf(std::int64_t latency_ns) {
  if (latency_ns < 0) return 0;
  const auto us = static_cast<std::uint64_t>(latency_ns) / 1000U;
  if (us < kFineBins) return static_cast<std::size_t>(us);
  const std::uint64_t coarse = (us - kFineBins) / kCoarseWidthUs;
  if (coarse < kCoarseBins) return kFineBins + static_cast<std::size_t>(coarse);
  return kBins - 1;
}

double LatencyStats::BinLowerUs(std::size_t bin) {
  if (bin < kFineBins) return static_cast<double>(bin);
  return static_cast<double>(kFineBins + (bin - kFineBins) * kCoarseWidthUs);
}

void LatencyStats::Record(std::int64_t latency_ns, double time_s) {
  while (time_s >= next_slice_s_) {
    CloseSlice();
    next_slice_s_ += kSliceS;
    // A long pause (or a jump of the stepping clock) would close many empty
    // slices; one window's worth is enough to flush the old data.
    if (time_s - next_slice_s_ > kSliceS * static_cast<double>(kWindowSlices)) {
      for (std::size_t i = 0; i < kWindowSlices; ++i) CloseSlice();
      next_slice_s_ = time_s + kSliceS;
    }
  }
  const double us = latency_ns > 0 ? static_cast<double>(latency_ns) * 1e-3 : 0.0;
  ++running_[BinOf(latency_ns)];
  ++count_;
  sum_us_ += us;
  max_us_ = std::max(max_us_, us);
  slice_max_us_now_ = std::max(slice_max_us_now_, us);
  total_.max_us = max_us_;
  std::size_t b = 0;
  while (b + 1 < kLatencyBuckets && us >= kLatencyBucketUpperUs[b]) ++b;
  ++coarse_[b];
}

void LatencyStats::Summarise(std::size_t oldest, double window_max_us) {
  const auto& old = snapshots_[oldest];
  const std::uint64_t window_count = count_ - snapshot_counts_[oldest];
  // Rank of the p-th percentile: ceil(p n), at least 1.
  const std::uint64_t w50 = std::max<std::uint64_t>(1, (window_count + 1) / 2);
  const std::uint64_t w99 = std::max<std::uint64_t>(1, window_count - window_count / 100);
  const std::uint64_t t50 = std::max<std::uint64_t>(1, (count_ + 1) / 2);
  const std::uint64_t t99 = std::max<std::uint64_t>(1, count_ - count_ / 100);
  bool w50_done = window_count == 0;
  bool w99_done = window_count == 0;
  bool t50_done = count_ == 0;
  bool t99_done = count_ == 0;
  std::uint64_t wsum = 0;
  std::uint64_t tsum = 0;
  LatencySummary window;
  LatencySummary total;
  for (std::size_t b = 0; b < kBins && !(w50_done && w99_done && t50_done && t99_done); ++b) {
    wsum += running_[b] - old[b];
    tsum += running_[b];
    if (!w50_done && wsum >= w50) { window.p50_us = BinLowerUs(b); w50_done = true; }
    if (!w99_done && wsum >= w99) { window.p99_us = BinLowerUs(b); w99_done = true; }
    if (!t50_done && tsum >= t50) { total.p50_us = BinLowerUs(b); t50_done = true; }
    if (!t99_done && tsum >= t99) { total.p99_us = BinLowerUs(b); t99_done = true; }
  }
  window.max_us = window_max_us;
  total.max_us = max_us_;
  window_ = window;
  total_ = total;
}

void LatencyStats::CloseSlice() {
  // snapshots_[slice_index_] was taken kWindowSlices slices ago: the window
  // is everything recorded since.
  slice_max_us_[slice_index_] = slice_max_us_now_;
  slice_max_us_now_ = 0.0;
  Summarise(slice_index_, *std::max_element(slice_max_us_.begin(), slice_max_us_.end()));
  snapshots_[slice_index_] = running_;
  snapshot_counts_[slice_index_] = count_;
  slice_index_ = (slice_index_ + 1) % kWindowSlices;
}

void LatencyStats::Refresh() {
  // The window so far: from the oldest snapshot up to now (a little over one
  // second), without closing a slice.
  const double window_max =
      std::max(slice_max_us_now_, *std::max_element(slice_max_us_.begin(), slice_max_us_.end()));
  Summarise(slice_index_, window_max);
}

}  // namespace mecanumd
