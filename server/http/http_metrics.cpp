#include "server/http/http_metrics.hpp"

#include <array>

namespace mecanumd::server {

void HttpMetrics::Count(std::string_view route, std::string_view method, int status) {
  static constexpr std::array<std::string_view, 7> kMethods{"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"};
  std::string_view label = "other";
  for (std::string_view m : kMethods) {
    if (m == method) label = m;
  }
  std::lock_guard lock(mutex_);
  ++counts_[std::make_tuple(route, label, status)];
}

std::vector<HttpMetrics::Row> HttpMetrics::Snapshot() const {
  std::vector<Row> rows;
  std::lock_guard lock(mutex_);
  rows.reserve(counts_.size());
  for (const auto& [key, count] : counts_) {
    rows.push_back(Row{std::string(std::get<0>(key)), std::string(std::get<1>(key)), std::get<2>(key), count});
  }
  return rows;
}

}  // namespace mecanumd::server
