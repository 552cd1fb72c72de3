#pragma once
// Request counts for /metrics, by route pattern (never the raw path, so the
// number of series stays bounded), method and status. Any thread.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

namespace mecanumd::server {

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

 private:
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string_view, std::string_view, int>, std::uint64_t> counts_;
};

}  // namespace mecanumd::server
