#pragma once
// Request counts for /metrics, by route pattern (never the raw path, so the
// number of series stays bounded), method and status. Any thread.

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

namespace mecanumd::server {

/// Why the HTTP front (http_front.cpp) answered or dropped a connection itself,
/// before any route ran. Labels of mecanumd_http_refused_total.
enum class EdgeRefusal : std::size_t {
  kHeaderTooLarge,   ///< 431 header_too_large
  kUriTooLong,       ///< 414 uri_too_long
  kLengthRequired,   ///< 411 length_required (Transfer-Encoding)
  kPayloadTooLarge,  ///< 413 payload_too_large (Content-Length over the limit)
  kBadRequest,       ///< 400 bad_request (framing the front cannot trust)
  kRequestTimeout,   ///< 408 request_timeout
  kCapacity,         ///< 503 server_busy: every connection slot busy with a request being served
  kFdLimit,          ///< closed unanswered: the process is out of file descriptors
  kCount
};
inline constexpr std::array<const char*, static_cast<std::size_t>(EdgeRefusal::kCount)> kEdgeRefusalNames{
    "header_too_large", "uri_too_long", "length_required", "payload_too_large", "bad_request", "request_timeout", "capacity", "fd_limit"};

/// Connection timeouts of the front. Labels of mecanumd_http_timeouts_total.
enum class EdgeTimeout : std::size_t {
  kRequest,  ///< a request begun but not complete in time (answered 408)
  kIdle,     ///< no byte of a next request in time (closed quietly)
  kWrite,    ///< the client did not read the reply in time (closed)
  kCount
};
inline constexpr std::array<const char*, static_cast<std::size_t>(EdgeTimeout::kCount)> kEdgeTimeoutNames{"request", "idle", "write"};

/// A copy of the front's counters, for /metrics.
struct HttpEdgeStats {
  std::uint64_t connections_open{0};
  std::uint64_t connections_accepted{0};
  std::uint64_t connections_evicted{0};
  std::array<std::uint64_t, static_cast<std::size_t>(EdgeRefusal::kCount)> refused{};
  std::array<std::uint64_t, static_cast<std::size_t>(EdgeTimeout::kCount)> timeouts{};
};

/// The front's counters (written by its epoll thread, read by /metrics). Lock-free.
class HttpEdgeCounters {
 public:
  void Opened() { open_.fetch_add(1, std::memory_order_relaxed); accepted_.fetch_add(1, std::memory_order_relaxed); }
  void Closed() { open_.fetch_sub(1, std::memory_order_relaxed); }
  void Evicted() { evicted_.fetch_add(1, std::memory_order_relaxed); }
  void Refused(EdgeRefusal r) { refused_[static_cast<std::size_t>(r)].fetch_add(1, std::memory_order_relaxed); }
  void TimedOut(EdgeTimeout t) { timeouts_[static_cast<std::size_t>(t)].fetch_add(1, std::memory_order_relaxed); }
  [[nodiscard]] HttpEdgeStats Snapshot() const {
    HttpEdgeStats s;
    s.connections_open = open_.load(std::memory_order_relaxed);
    s.connections_accepted = accepted_.load(std::memory_order_relaxed);
    s.connections_evicted = evicted_.load(std::memory_order_relaxed);
    for (std::size_t i = 0; i < s.refused.size(); ++i) s.refused[i] = refused_[i].load(std::memory_order_relaxed);
    for (std::size_t i = 0; i < s.timeouts.size(); ++i) s.timeouts[i] = timeouts_[i].load(std::memory_order_relaxed);
    return s;
  }

 private:
  std::atomic<std::uint64_t> open_{0};
  std::atomic<std::uint64_t> accepted_{0};
  std::atomic<std::uint64_t> evicted_{0};
  std::array<std::atomic<std::uint64_t>, static_cast<std::size_t>(EdgeRefusal::kCount)> refused_{};
  std::array<std::atomic<std::uint64_t>, static_cast<std::size_t>(EdgeTimeout::kCount)> timeouts_{};
};

class HttpMetrics {
 public:
  struct Row {
    std::string route;
    std::string method;
    int status{0};
    std::uint64_t count{0};
  };

  /// Counts one answered request. `route` must outlive this object (a route
  /// pattern kept by the Router, or a string literal): it is stored as a view,
  /// so counting allocates only for a new series. Methods other than the
  /// standard ones count as "other".
  void Count(std::string_view route, std::string_view method, int status);
  /// Every series, sorted by route, method, status.
  [[nodiscard]] std::vector<Row> Snapshot() const;

  /// The HTTP front's connection counters (it keeps a reference).
  [[nodiscard]] HttpEdgeCounters& edge() { return edge_; }
  [[nodiscard]] HttpEdgeStats EdgeSnapshot() const { return edge_.Snapshot(); }

 private:
  HttpEdgeCounters edge_;
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string_view, std::string_view, int>, std::uint64_t> counts_;
};

}  // namespace mecanumd::server
