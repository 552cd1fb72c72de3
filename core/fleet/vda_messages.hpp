#pragma once
// VDA 5050 2.1.0 messages from master control (order, instantActions) as
// plain values, and their strict parsing. Pure: no I/O, no threads.
//
// Parsing answers with the spec's error types: a message that breaks the
// schema (missing or mistyped field, an unknown field, an array or string
// over the limits the factsheet announces) is a "validationError"; a
// well-formed order this vehicle cannot use (fields it cannot honour, actions
// it cannot perform, a map it does not have, broken sequence ids or
// base/horizon rules) is an "orderError". Every error names the field.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace mecanumd::fleet {

inline constexpr const char* kProtocolVersion = "2.1.0";
inline constexpr const char* kMajorVersionTopic = "v2";

/// Limits announced in the factsheet's protocolLimits and enforced on input.
inline constexpr std::size_t kMaxMessageBytes = 256 * 1024;
inline constexpr std::size_t kMaxIdLen = 128;
inline constexpr std::size_t kMaxStringLen = 1024;  ///< descriptions, parameter keys
inline constexpr std::size_t kMaxOrderNodes = 500;
inline constexpr std::size_t kMaxOrderEdges = kMaxOrderNodes - 1;
inline constexpr std::size_t kMaxNodeActions = 16;
inline constexpr std::size_t kMaxEdgeActions = 16;
inline constexpr std::size_t kMaxActionParameters = 16;
inline constexpr std::size_t kMaxInstantActions = 32;
inline constexpr double kMaxCoordinate_m = 1.0e6;

/// One entry of state.errors.
struct VdaError {
  std::string type;   ///< errorType, e.g. "validationError"
  std::string level;  ///< "WARNING" or "FATAL"
  std::vector<std::pair<std::string, std::string>> references;  ///< errorReferences (key, value)
  std::string description;
  std::string hint;
  bool operator==(const VdaError&) const = default;
};

[[nodiscard]] nlohmann::json ErrorToJson(const VdaError& e);

enum class BlockingType : std::uint8_t { kNone, kSoft, kHard };

struct ActionParameter {
  std::string key;
  nlohmann::json value;
  bool operator==(const ActionParameter&) const = default;
};

struct Action {
  std::string action_type;
  std::string action_id;
  std::string description;
  BlockingType blocking{BlockingType::kNone};
  std::vector<ActionParameter> parameters;
  /// The parameter named `key`, or nullptr.
  [[nodiscard]] const nlohmann::json* Parameter(const std::string& key) const;
  bool operator==(const Action&) const = default;
};

struct NodePosition {
  double x{0.0};
  double y{0.0};
  std::optional<double> theta;
  double allowed_deviation_xy{0.0};               ///< 0: the vehicle's normal tolerance
  std::optional<double> allowed_deviation_theta;  ///< absent or 0: the vehicle's normal tolerance
  std::string map_id;
  std::string map_description;
  bool operator==(const NodePosition&) const = default;
};

struct Node {
  std::string node_id;
  std::uint32_t sequence_id{0};
  std::string description;
  bool released{false};
  std::optional<NodePosition> position;
  std::vector<Action> actions;
  bool operator==(const Node&) const = default;
};

struct Edge {
  std::string edge_id;
  std::uint32_t sequence_id{0};
  std::string description;
  bool released{false};
  std::string start_node_id;
  std::string end_node_id;
  std::optional<double> max_speed_m_s;
  std::optional<double> length_m;
  std::vector<Action> actions;
  bool operator==(const Edge&) const = default;
};

struct Header {
  std::uint32_t header_id{0};
  std::string timestamp;
  std::string version;
  std::string manufacturer;
  std::string serial_number;
};

struct Order {
  Header header;
  std::string order_id;
  std::uint32_t order_update_id{0};
  std::string zone_set_id;
  std::vector<Node> nodes;
  std::vector<Edge> edges;
};

struct InstantActions {
  Header header;
  std::vector<Action> actions;
};

/// Who this vehicle is: incoming headers must name it, nodes must lie on its map.
struct VehicleIdentity {
  std::string manufacturer;
  std::string serial_number;
  std::string map_id;
};

/// The errors a rejected message produces (at least one).
using Rejection = std::vector<VdaError>;

/// Parses an order payload (the raw MQTT bytes). validationError for a
/// malformed message, orderError for a well-formed one this vehicle cannot
/// execute; either way the vehicle keeps what it had.
[[nodiscard]] std::variant<Order, Rejection> ParseOrder(std::string_view payload, const VehicleIdentity& self);

/// Parses an instantActions payload. Only the message's shape is checked
/// here; whether an action is supported is decided when it runs.
[[nodiscard]] std::variant<InstantActions, Rejection> ParseInstantActions(std::string_view payload, const VehicleIdentity& self);

/// ISO 8601 UTC with milliseconds, "2026-12-16T17:40:03.120Z", of a system_clock time in ms since the epoch.
[[nodiscard]] std::string FormatTimestamp(std::int64_t unix_ms);

}  // namespace mecanumd::fleet
