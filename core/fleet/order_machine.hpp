#pragma once
// The VDA 5050 order state of one vehicle (6.6, 6.10): which order it holds,
// the nodes and edges still to traverse (base and horizon), the last node
// traversed, the action states, and the order-related warnings that stand
// until the next order is accepted. Pure: fed with orders, poses and
// instant-action outcomes; no I/O, no threads, no clock.

#include "core/fleet/vda_messages.hpp"
#include "core/kinematics/types.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mecanumd::fleet {

/// The vehicle's "normal tolerance" (6.6.1): used for a node whose
/// allowedDeviationXY / allowedDeviationTheta is absent or 0.
struct Tolerances {
  double xy_m{0.05};
  double theta_rad{0.10};
};

enum class ActionStatus : std::uint8_t { kWaiting, kInitializing, kRunning, kFinished, kFailed };
[[nodiscard]] const char* ActionStatusName(ActionStatus s);

struct ActionState {
  std::string action_id;
  std::string action_type;
  std::string description;
  ActionStatus status{ActionStatus::kWaiting};
  std::string result;
  [[nodiscard]] bool terminal() const { return status == ActionStatus::kFinished || status == ActionStatus::kFailed; }
};

/// At most this many action states are kept; the oldest finished or failed go first.
inline constexpr std::size_t kMaxActionStates = 32;

class OrderMachine {
 public:
  explicit OrderMachine(Tolerances tolerances = {}) : tolerances_(tolerances) {}

  enum class Outcome : std::uint8_t {
    kAcceptedNew,       ///< a new order replaced the (finished) previous one
    kAcceptedUpdate,    ///< an update was stitched onto the current order
    kIgnoredDuplicate,  ///< same orderId and orderUpdateId again: ignored (6.6.4.3)
    kRejected,          ///< see errors; nothing changed
  };
  struct AcceptResult {
    Outcome outcome{Outcome::kRejected};
    Rejection errors;
  };

  /// The acceptance process of Figure 8 for a parsed order, with the
  /// vehicle at `pose`. `can_start` empty means the vehicle may take a new
  /// order now; otherwise it is why not (e-stop, fault, local operator) and
  /// a new order or an update is rejected with that text.
  [[nodiscard]] AcceptResult Accept(const Order& order, const Pose2d& pose, const std::string& cannot_start = "");

  /// Counts every next released node whose deviation range holds `pose` as
  /// traversed (removing it and the edge leading to it, setting lastNodeId).
  /// Returns how many were traversed.
  int Advance(const Pose2d& pose) { return Advance(pose, pose); }
  /// The same for the motion from `from` to `to` (one sampling step): a node
  /// counts as traversed when the straight move between them passes within
  /// its deviation range, so a fast pass between two samples is not missed.
  int Advance(const Pose2d& from, const Pose2d& to);

  /// Drops the nodes and edges still to go (cancelOrder, or the vehicle
  /// stopping the order itself); orderId and orderUpdateId are kept.
  void ClearRoute();

  /// 6.6.2 step 3: nodeStates not empty, or an action not yet FINISHED/FAILED.
  [[nodiscard]] bool Active() const;
  /// The released nodes still ahead (the path to drive), in order.
  [[nodiscard]] std::vector<Node> ReleasedAhead() const;
  /// The edges on the way to the released nodes ahead.
  [[nodiscard]] std::vector<Edge> ReleasedEdgesAhead() const;
  [[nodiscard]] bool HasHorizon() const;
  /// 6.10.3: the base is running low (on the last released edge) while a horizon waits.
  [[nodiscard]] bool NewBaseRequest() const;

  /// Whether `pose` is within node's deviation range (xy, and theta when the node has one).
  [[nodiscard]] bool WithinDeviation(const Node& node, const Pose2d& pose) const;
  /// The closest point to the node on the move from `from` to `to` (heading interpolated) is within its range.
  [[nodiscard]] bool PassesWithin(const Node& node, const Pose2d& from, const Pose2d& to) const;
  [[nodiscard]] double DeviationXY(const Node& node) const;

  // Action states (instant actions; orders carry no actions this vehicle can perform).
  ActionState& AddAction(const Action& action, ActionStatus status);
  void SetActionStatus(const std::string& action_id, ActionStatus status, const std::string& result = "");
  [[nodiscard]] const std::vector<ActionState>& action_states() const { return action_states_; }

  /// Warnings about received orders; they stand until an order is accepted (6.6.4).
  void AddOrderError(VdaError error);
  [[nodiscard]] const std::vector<VdaError>& order_errors() const { return order_errors_; }

  void AddDistance(double d_m) { distance_since_last_node_m_ += d_m; }
  /// initPosition: the node the vehicle now stands on.
  void SetLastNode(const std::string& node_id) { last_node_id_ = node_id; distance_since_last_node_m_ = 0.0; }

  [[nodiscard]] const std::string& order_id() const { return order_id_; }
  [[nodiscard]] std::uint32_t order_update_id() const { return order_update_id_; }
  [[nodiscard]] const std::string& last_node_id() const { return last_node_id_; }
  [[nodiscard]] std::uint32_t last_node_sequence_id() const { return last_node_sequence_id_; }
  [[nodiscard]] const std::vector<Node>& node_states() const { return node_states_; }
  [[nodiscard]] const std::vector<Edge>& edge_states() const { return edge_states_; }
  [[nodiscard]] double distance_since_last_node_m() const { return distance_since_last_node_m_; }
  /// Bumped on every change a state message must report.
  [[nodiscard]] std::uint64_t revision() const { return revision_; }

 private:
  void Traverse();
  VdaError Error(const std::string& type, const Order& order, std::vector<std::pair<std::string, std::string>> refs, const std::string& text) const;

  Tolerances tolerances_;
  std::string order_id_;
  std::uint32_t order_update_id_{0};
  std::string last_node_id_;
  std::uint32_t last_node_sequence_id_{0};
  std::vector<Node> node_states_;
  std::vector<Edge> edge_states_;
  std::vector<ActionState> action_states_;
  std::vector<VdaError> order_errors_;
  double distance_since_last_node_m_{0.0};
  std::uint64_t revision_{0};
};

}  // namespace mecanumd::fleet
