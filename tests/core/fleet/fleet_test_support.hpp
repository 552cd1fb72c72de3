#pragma once
// Builders of VDA 5050 orders for the core/fleet tests.

#include "core/fleet/vda_messages.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace mecanumd::fleet::test {

inline const VehicleIdentity kSelf{"mecanumd", "robot-1", "floor1"};

struct P {
  std::string id;
  double x, y;
  bool released{true};
};

/// An order through `points`, node sequence ids from `first_seq`.
inline nlohmann::json OrderJson(const std::string& order_id, unsigned update_id, const std::vector<P>& points, unsigned first_seq = 0) {
  nlohmann::json nodes = nlohmann::json::array(), edges = nlohmann::json::array();
  for (std::size_t i = 0; i < points.size(); ++i) {
    nodes.push_back({{"nodeId", points[i].id},
                     {"sequenceId", first_seq + 2 * i},
                     {"released", points[i].released},
                     {"nodePosition", {{"x", points[i].x}, {"y", points[i].y}, {"mapId", "floor1"}, {"allowedDeviationXY", 0.1}}},
                     {"actions", nlohmann::json::array()}});
    if (i > 0) {
      edges.push_back({{"edgeId", points[i - 1].id + "-" + points[i].id},
                       {"sequenceId", first_seq + 2 * i - 1},
                       {"released", points[i].released},
                       {"startNodeId", points[i - 1].id},
                       {"endNodeId", points[i].id},
                       {"actions", nlohmann::json::array()}});
    }
  }
  return {{"headerId", 1},       {"timestamp", "2026-12-16T10:00:00.00Z"}, {"version", "2.1.0"}, {"manufacturer", "mecanumd"},
          {"serialNumber", "robot-1"}, {"orderId", order_id},                 {"orderUpdateId", update_id}, {"nodes", nodes},
          {"edges", edges}};
}

inline Order MustParse(const nlohmann::json& j) {
  auto r = ParseOrder(j.dump(), kSelf);
  if (auto* rej = std::get_if<Rejection>(&r)) throw std::runtime_error("rejected: " + rej->front().description);
  return std::get<Order>(r);
}

}  // namespace mecanumd::fleet::test
