#include "core/fleet/order_machine.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mecanumd::fleet {

namespace {

double WrapPi(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

bool SameNode(const Node& n, const std::string& id, std::uint32_t seq) { return n.node_id == id && n.sequence_id == seq; }

}  // namespace

const char* ActionStatusName(ActionStatus s) {
  switch (s) {
    case ActionStatus::kWaiting: return "WAITING";
    case ActionStatus::kInitializing: return "INITIALIZING";
    case ActionStatus::kRunning: return "RUNNING";
    case ActionStatus::kFinished: return "FINISHED";
    case ActionStatus::kFailed: return "FAILED";
  }
  return "FAILED";
}

double OrderMachine::DeviationXY(const Node& node) const {
  const double d = node.position ? node.position->allowed_deviation_xy : 0.0;
  return d > 0.0 ? d : tolerances_.xy_m;
}

bool OrderMachine::WithinDeviation(const Node& node, const Pose2d& pose) const {
  if (!node.position) return false;
  const double dx = pose.x_m - node.position->x, dy = pose.y_m - node.position->y;
  if (std::hypot(dx, dy) > DeviationXY(node)) return false;
  if (node.position->theta) {
    const double allowed = node.position->allowed_deviation_theta && *node.position->allowed_deviation_theta != 0.0
                               ? std::fabs(*node.position->allowed_deviation_theta)
                               : tolerances_.theta_rad;
    if (std::fabs(WrapPi(pose.theta_rad - *node.position->theta)) > allowed) return false;
  }
  return true;
}

bool OrderMachine::Active() const {
  if (!node_states_.empty()) return true;
  return std::any_of(action_states_.begin(), action_states_.end(), [](const ActionState& a) { return !a.terminal(); });
}

VdaError OrderMachine::Error(const std::string& type, const Order& order, std::vector<std::pair<std::string, std::string>> refs,
                             const std::string& text) const {
  VdaError e{type, "WARNING", {{"topic", "order"}, {"headerId", std::to_string(order.header.header_id)}, {"orderId", order.order_id},
                               {"orderUpdateId", std::to_string(order.order_update_id)}},
             text, ""};
  e.references.insert(e.references.end(), refs.begin(), refs.end());
  e.hint = type == "orderUpdateError" ? "the vehicle keeps and continues its current order" : "the order was not taken";
  return e;
}

OrderMachine::AcceptResult OrderMachine::Accept(const Order& order, const Pose2d& pose, const std::string& cannot_start) {
  AcceptResult r;
  const Node& first = order.nodes.front();
  auto reject = [&](VdaError e) {
    r.outcome = Outcome::kRejected;
    r.errors.push_back(e);
    AddOrderError(std::move(e));
    return r;
  };
  const bool same_order = !order_id_.empty() && order.order_id == order_id_;
  if (same_order && order.order_update_id < order_update_id_) {
    return reject(Error("orderUpdateError", order, {{"field", "/orderUpdateId"}},
                        "orderUpdateId " + std::to_string(order.order_update_id) + " is older than the vehicle's " + std::to_string(order_update_id_) +
                            " for order \"" + order_id_ + "\""));
  }
  if (same_order && order.order_update_id == order_update_id_) {
    r.outcome = Outcome::kIgnoredDuplicate;
    return r;
  }
  if (!cannot_start.empty()) return reject(Error("orderError", order, {}, cannot_start));

  if (!same_order) {
    if (Active()) {
      return reject(Error("orderError", order, {{"field", "/orderId"}},
                          "the vehicle is still executing order \"" + order_id_ + "\" (nodeStates or running actions left); "
                          "cancel it with the instant action cancelOrder first"));
    }
    if (!WithinDeviation(first, pose)) {
      return reject(Error("orderError", order, {{"nodeId", first.node_id}, {"field", "/nodes/0/nodePosition"}},
                          "the first node \"" + first.node_id + "\" is not trivially reachable: the vehicle is not within its deviation range " +
                              "(allowedDeviationXY " + std::to_string(DeviationXY(first)) + " m)"));
    }
    order_id_ = order.order_id;
    order_update_id_ = order.order_update_id;
    node_states_ = order.nodes;
    edge_states_ = order.edges;
    // A new order clears the finished actions of the previous one.
    std::erase_if(action_states_, [](const ActionState& a) { return a.terminal(); });
    order_errors_.clear();
    // The first node is where the vehicle stands: traversed at once.
    Traverse();
    r.outcome = Outcome::kAcceptedNew;
    ++revision_;
    return r;
  }

  // An update of the current order (6.6.2, Figure 8 steps 7 and 8).
  const std::vector<Node> base_ahead = ReleasedAhead();
  if (!base_ahead.empty() || HasHorizon()) {
    // Still running or waiting for an update: must continue at the decision point.
    const bool on_decision = base_ahead.empty() ? SameNode(first, last_node_id_, last_node_sequence_id_)
                                                : SameNode(first, base_ahead.back().node_id, base_ahead.back().sequence_id);
    if (!on_decision) {
      const std::string want = base_ahead.empty() ? last_node_id_ + "\" (sequenceId " + std::to_string(last_node_sequence_id_)
                                                  : base_ahead.back().node_id + "\" (sequenceId " + std::to_string(base_ahead.back().sequence_id);
      return reject(Error("orderUpdateError", order, {{"nodeId", first.node_id}, {"field", "/nodes/0"}},
                          "the update's first node \"" + first.node_id + "\" (sequenceId " + std::to_string(first.sequence_id) +
                              ") is not the decision point, the last base node \"" + want + ")"));
    }
  } else if (!SameNode(first, last_node_id_, last_node_sequence_id_)) {
    return reject(Error("orderUpdateError", order, {{"nodeId", first.node_id}, {"field", "/nodes/0"}},
                        "the update's first node \"" + first.node_id + "\" (sequenceId " + std::to_string(first.sequence_id) +
                            ") is not the last traversed node \"" + last_node_id_ + "\" (sequenceId " + std::to_string(last_node_sequence_id_) + ")"));
  }
  // Stitch: the horizon is replaced, the stitching node keeps its first
  // contents, the rest is appended.
  std::erase_if(node_states_, [](const Node& n) { return !n.released; });
  std::erase_if(edge_states_, [](const Edge& e) { return !e.released; });
  node_states_.insert(node_states_.end(), order.nodes.begin() + 1, order.nodes.end());
  edge_states_.insert(edge_states_.end(), order.edges.begin(), order.edges.end());
  order_update_id_ = order.order_update_id;
  order_errors_.clear();
  r.outcome = Outcome::kAcceptedUpdate;
  ++revision_;
  return r;
}

void OrderMachine::Traverse() {
  const Node n = node_states_.front();
  node_states_.erase(node_states_.begin());
  // Traversing a node leaves the edge leading to it.
  std::erase_if(edge_states_, [&](const Edge& e) { return e.sequence_id < n.sequence_id; });
  last_node_id_ = n.node_id;
  last_node_sequence_id_ = n.sequence_id;
  distance_since_last_node_m_ = 0.0;
  ++revision_;
}

bool OrderMachine::PassesWithin(const Node& node, const Pose2d& from, const Pose2d& to) const {
  if (!node.position) return false;
  const double sx = to.x_m - from.x_m, sy = to.y_m - from.y_m;
  const double len2 = sx * sx + sy * sy;
  double k = 0.0;
  if (len2 > 0.0) k = std::clamp(((node.position->x - from.x_m) * sx + (node.position->y - from.y_m) * sy) / len2, 0.0, 1.0);
  const Pose2d closest{from.x_m + k * sx, from.y_m + k * sy, from.theta_rad + k * WrapPi(to.theta_rad - from.theta_rad)};
  return WithinDeviation(node, closest) || WithinDeviation(node, to);
}

int OrderMachine::Advance(const Pose2d& from, const Pose2d& to) {
  int traversed = 0;
  while (!node_states_.empty() && node_states_.front().released && PassesWithin(node_states_.front(), from, to)) {
    Traverse();
    ++traversed;
  }
  return traversed;
}

void OrderMachine::ClearRoute() {
  if (node_states_.empty() && edge_states_.empty()) return;
  node_states_.clear();
  edge_states_.clear();
  ++revision_;
}

std::vector<Node> OrderMachine::ReleasedAhead() const {
  std::vector<Node> out;
  for (const Node& n : node_states_) {
    if (!n.released) break;
    out.push_back(n);
  }
  return out;
}

std::vector<Edge> OrderMachine::ReleasedEdgesAhead() const {
  std::vector<Edge> out;
  for (const Edge& e : edge_states_) {
    if (!e.released) break;
    out.push_back(e);
  }
  return out;
}

bool OrderMachine::HasHorizon() const {
  return std::any_of(node_states_.begin(), node_states_.end(), [](const Node& n) { return !n.released; });
}

bool OrderMachine::NewBaseRequest() const { return HasHorizon() && ReleasedAhead().size() <= 1; }

ActionState& OrderMachine::AddAction(const Action& action, ActionStatus status) {
  if (action_states_.size() >= kMaxActionStates) {
    const auto old = std::find_if(action_states_.begin(), action_states_.end(), [](const ActionState& a) { return a.terminal(); });
    action_states_.erase(old != action_states_.end() ? old : action_states_.begin());
  }
  action_states_.push_back({action.action_id, action.action_type, action.description, status, ""});
  ++revision_;
  return action_states_.back();
}

void OrderMachine::SetActionStatus(const std::string& action_id, ActionStatus status, const std::string& result) {
  for (auto it = action_states_.rbegin(); it != action_states_.rend(); ++it) {
    if (it->action_id == action_id) {
      if (it->status == status && it->result == result) return;
      it->status = status;
      if (!result.empty()) it->result = result;
      ++revision_;
      return;
    }
  }
}

void OrderMachine::AddOrderError(VdaError error) {
  if (order_errors_.size() >= 8) order_errors_.erase(order_errors_.begin());
  order_errors_.push_back(std::move(error));
  ++revision_;
}

}  // namespace mecanumd::fleet
