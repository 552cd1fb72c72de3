#include "core/fleet/vda_messages.hpp"

#include <cmath>
#include <ctime>
#include <regex>
#include <set>
#include <stdexcept>

namespace mecanumd::fleet {

using nlohmann::json;

namespace {

// A schema violation at a JSON pointer; becomes one validationError.
struct Invalid {
  std::string field;
  std::string message;
};

// An order this vehicle cannot use; becomes one orderError.
struct Unusable {
  std::vector<std::pair<std::string, std::string>> references;
  std::string message;
};

std::string TypeOf(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number_integer()) return "an integer";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  return "an object";
}

// Reads one JSON object strictly: each field once by its schema type; Finish()
// refuses fields the schema does not have.
class Fields {
 public:
  Fields(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw Invalid{path_.empty() ? "/" : path_, "must be an object, got " + TypeOf(j_)};
  }
  [[nodiscard]] std::string At(const std::string& key) const { return path_ + "/" + key; }
  [[nodiscard]] bool Has(const std::string& key) const { return j_.contains(key); }
  const json& Raw(const std::string& key, bool required) {
    seen_.insert(key);
    if (!j_.contains(key)) {
      if (required) throw Invalid{At(key), "is required"};
      static const json kNull;
      return kNull;
    }
    return j_.at(key);
  }
  std::optional<std::string> String(const std::string& key, bool required, std::size_t max_len) {
    const json& v = Raw(key, required);
    if (v.is_null() && !Has(key)) return std::nullopt;
    if (!v.is_string()) throw Invalid{At(key), "must be a string, got " + TypeOf(v)};
    const auto& s = v.get_ref<const std::string&>();
    if (s.size() > max_len) throw Invalid{At(key), "must be at most " + std::to_string(max_len) + " characters, got " + std::to_string(s.size())};
    return s;
  }
  std::string Id(const std::string& key) {
    std::string s = *String(key, true, kMaxIdLen);
    if (s.empty()) throw Invalid{At(key), "must not be empty"};
    return s;
  }
  std::optional<double> Number(const std::string& key, bool required, double lo, double hi) {
    const json& v = Raw(key, required);
    if (v.is_null() && !Has(key)) return std::nullopt;
    if (!v.is_number()) throw Invalid{At(key), "must be a number, got " + TypeOf(v)};
    const double d = v.get<double>();
    if (!std::isfinite(d) || d < lo || d > hi) {
      throw Invalid{At(key), "must be between " + json(lo).dump() + " and " + json(hi).dump() + ", got " + v.dump()};
    }
    return d;
  }
  std::optional<std::uint32_t> Uint32(const std::string& key, bool required) {
    const json& v = Raw(key, required);
    if (v.is_null() && !Has(key)) return std::nullopt;
    if (!v.is_number_integer() || (v.is_number_integer() && !v.is_number_unsigned() && v.get<std::int64_t>() < 0) ||
        (v.is_number_unsigned() && v.get<std::uint64_t>() > 0xffffffffULL)) {
      throw Invalid{At(key), "must be an integer between 0 and 4294967295, got " + (v.is_number() ? v.dump() : TypeOf(v))};
    }
    return static_cast<std::uint32_t>(v.get<std::uint64_t>());
  }
  std::optional<bool> Bool(const std::string& key, bool required) {
    const json& v = Raw(key, required);
    if (v.is_null() && !Has(key)) return std::nullopt;
    if (!v.is_boolean()) throw Invalid{At(key), "must be true or false, got " + TypeOf(v)};
    return v.get<bool>();
  }
  const json& Array(const std::string& key, bool required, std::size_t max_items) {
    const json& v = Raw(key, required);
    if (v.is_null() && !Has(key)) return v;
    if (!v.is_array()) throw Invalid{At(key), "must be an array, got " + TypeOf(v)};
    if (v.size() > max_items) throw Invalid{At(key), "may hold at most " + std::to_string(max_items) + " entries, got " + std::to_string(v.size())};
    return v;
  }
  const json& Object(const std::string& key) {
    const json& v = Raw(key, false);
    return v;
  }
  void Finish() const {
    for (const auto& [k, v] : j_.items()) {
      if (!seen_.count(k)) throw Invalid{At(k), "is not a field of this message (VDA 5050 2.1.0)"};
    }
  }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> seen_;
};

constexpr double kPi = 3.14159265359;

void CheckIso8601(const std::string& ts, const std::string& field) {
  // date-time as JSON Schema's "format": date-time (RFC 3339) reads it.
  static const std::regex kDateTime(R"(^\d{4}-\d{2}-\d{2}[Tt]\d{2}:\d{2}:\d{2}(\.\d+)?([Zz]|[+-]\d{2}:\d{2})$)");
  if (!std::regex_match(ts, kDateTime)) throw Invalid{field, "must be an ISO 8601 UTC time like \"2017-04-15T11:40:03.12Z\", got \"" + ts + "\""};
}

Header ReadHeader(Fields& f, const VehicleIdentity& self) {
  Header h;
  h.header_id = *f.Uint32("headerId", true);
  h.timestamp = *f.String("timestamp", true, 64);
  CheckIso8601(h.timestamp, "/timestamp");
  h.version = *f.String("version", true, 32);
  static const std::regex kVersion(R"(^2\.\d+\.\d+$)");
  if (!std::regex_match(h.version, kVersion)) {
    throw Invalid{"/version", "must be a VDA 5050 2.x.y version (this vehicle speaks " + std::string(kProtocolVersion) + "), got \"" + h.version + "\""};
  }
  h.manufacturer = *f.String("manufacturer", true, kMaxIdLen);
  if (h.manufacturer != self.manufacturer) {
    throw Invalid{"/manufacturer", "must be this vehicle's manufacturer \"" + self.manufacturer + "\", got \"" + h.manufacturer + "\""};
  }
  h.serial_number = *f.String("serialNumber", true, kMaxIdLen);
  if (h.serial_number != self.serial_number) {
    throw Invalid{"/serialNumber", "must be this vehicle's serial number \"" + self.serial_number + "\", got \"" + h.serial_number + "\""};
  }
  return h;
}

std::vector<Action> ReadActions(const json& arr, const std::string& path) {
  std::vector<Action> out;
  for (std::size_t i = 0; i < arr.size(); ++i) {
    Fields a(arr[i], path + "/" + std::to_string(i));
    Action action;
    action.action_type = *a.String("actionType", true, kMaxIdLen);
    if (action.action_type.empty()) throw Invalid{a.At("actionType"), "must not be empty"};
    action.action_id = a.Id("actionId");
    action.description = a.String("actionDescription", false, kMaxStringLen).value_or("");
    const std::string blocking = *a.String("blockingType", true, 16);
    if (blocking == "NONE") action.blocking = BlockingType::kNone;
    else if (blocking == "SOFT") action.blocking = BlockingType::kSoft;
    else if (blocking == "HARD") action.blocking = BlockingType::kHard;
    else throw Invalid{a.At("blockingType"), "must be one of NONE, SOFT, HARD, got \"" + blocking + "\""};
    const json& params = a.Array("actionParameters", false, kMaxActionParameters);
    if (params.is_array()) {
      for (std::size_t k = 0; k < params.size(); ++k) {
        Fields p(params[k], a.At("actionParameters") + "/" + std::to_string(k));
        ActionParameter parameter;
        parameter.key = *p.String("key", true, kMaxIdLen);
        const json& value = p.Raw("value", true);
        if (value.is_null()) throw Invalid{p.At("value"), "must be an array, boolean, number, string or object, got null"};
        if (value.dump().size() > kMaxStringLen) throw Invalid{p.At("value"), "must be at most " + std::to_string(kMaxStringLen) + " characters as JSON"};
        parameter.value = value;
        p.Finish();
        action.parameters.push_back(std::move(parameter));
      }
    }
    a.Finish();
    out.push_back(std::move(action));
  }
  return out;
}

// Fields of the schema this vehicle cannot honour: reported as orderError.
void CannotUse(Fields& f, const std::vector<std::string>& keys, const std::string& what_id, const std::string& id,
               std::vector<Unusable>& unusable) {
  for (const std::string& key : keys) {
    if (f.Has(key)) {
      (void)f.Raw(key, false);
      unusable.push_back({{{what_id, id}, {"field", f.At(key)}},
                          "field \"" + f.At(key) + "\" cannot be used by this vehicle (mecanumd does not honour " + key + ")"});
    }
  }
}

json ParsePayload(std::string_view payload) {
  if (payload.size() > kMaxMessageBytes) {
    throw Invalid{"/", "the message is larger than " + std::to_string(kMaxMessageBytes) + " bytes, the most this vehicle accepts (factsheet msgLen)"};
  }
  try {
    return json::parse(payload);
  } catch (const json::parse_error& e) {
    throw Invalid{"/", std::string("is not valid JSON: ") + e.what()};
  }
}

VdaError ValidationError(const Invalid& e, const std::string& topic, const json& message) {
  VdaError err{"validationError", "WARNING", {{"topic", topic}}, "field \"" + e.field + "\" " + e.message, ""};
  if (message.is_object()) {
    if (message.contains("headerId") && message["headerId"].is_number_integer()) err.references.push_back({"headerId", message["headerId"].dump()});
    if (topic == "order" && message.contains("orderId") && message["orderId"].is_string()) {
      err.references.push_back({"orderId", message["orderId"].get<std::string>().substr(0, kMaxIdLen)});
    }
  }
  err.references.push_back({"field", e.field});
  err.hint = "the message was ignored; fix the field and send it again";
  return err;
}

}  // namespace

const json* Action::Parameter(const std::string& key) const {
  for (const auto& p : parameters) {
    if (p.key == key) return &p.value;
  }
  return nullptr;
}

json ErrorToJson(const VdaError& e) {
  json refs = json::array();
  for (const auto& [k, v] : e.references) refs.push_back({{"referenceKey", k}, {"referenceValue", v}});
  json out = {{"errorType", e.type}, {"errorLevel", e.level}, {"errorReferences", refs}, {"errorDescription", e.description}};
  if (!e.hint.empty()) out["errorHint"] = e.hint;
  return out;
}

std::variant<Order, Rejection> ParseOrder(std::string_view payload, const VehicleIdentity& self) {
  json message;
  Order order;
  std::vector<Unusable> unusable;
  try {
    message = ParsePayload(payload);
    Fields top(message, "");
    order.header = ReadHeader(top, self);
    order.order_id = top.Id("orderId");
    order.order_update_id = *top.Uint32("orderUpdateId", true);
    order.zone_set_id = top.String("zoneSetId", false, kMaxIdLen).value_or("");
    if (!order.zone_set_id.empty()) {
      unusable.push_back({{{"orderId", order.order_id}, {"field", "/zoneSetId"}}, "field \"/zoneSetId\" cannot be used by this vehicle (mecanumd has no zones)"});
    }
    const json& nodes = top.Array("nodes", true, kMaxOrderNodes);
    const json& edges = top.Array("edges", true, kMaxOrderEdges);
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      Fields n(nodes[i], "/nodes/" + std::to_string(i));
      Node node;
      node.node_id = n.Id("nodeId");
      node.sequence_id = *n.Uint32("sequenceId", true);
      node.description = n.String("nodeDescription", false, kMaxStringLen).value_or("");
      node.released = *n.Bool("released", true);
      const json& pos = n.Object("nodePosition");
      if (n.Has("nodePosition")) {
        Fields p(pos, n.At("nodePosition"));
        NodePosition np;
        np.x = *p.Number("x", true, -kMaxCoordinate_m, kMaxCoordinate_m);
        np.y = *p.Number("y", true, -kMaxCoordinate_m, kMaxCoordinate_m);
        np.theta = p.Number("theta", false, -kPi, kPi);
        np.allowed_deviation_xy = p.Number("allowedDeviationXY", false, 0.0, kMaxCoordinate_m).value_or(0.0);
        np.allowed_deviation_theta = p.Number("allowedDeviationTheta", false, -3.141592654, 3.141592654);
        np.map_id = *p.String("mapId", true, kMaxIdLen);
        np.map_description = p.String("mapDescription", false, kMaxStringLen).value_or("");
        p.Finish();
        node.position = np;
      }
      const json& actions = n.Array("actions", true, kMaxNodeActions);
      node.actions = ReadActions(actions, n.At("actions"));
      n.Finish();
      order.nodes.push_back(std::move(node));
    }
    for (std::size_t i = 0; i < edges.size(); ++i) {
      Fields e(edges[i], "/edges/" + std::to_string(i));
      Edge edge;
      edge.edge_id = e.Id("edgeId");
      edge.sequence_id = *e.Uint32("sequenceId", true);
      edge.description = e.String("edgeDescription", false, kMaxStringLen).value_or("");
      edge.released = *e.Bool("released", true);
      edge.start_node_id = e.Id("startNodeId");
      edge.end_node_id = e.Id("endNodeId");
      edge.max_speed_m_s = e.Number("maxSpeed", false, 0.0, 1000.0);
      edge.length_m = e.Number("length", false, 0.0, 2.0 * kMaxCoordinate_m);
      // Schema fields of an edge that mecanumd cannot honour: type-checked
      // loosely (the schema's types) and then refused as orderError.
      for (const char* key : {"maxHeight", "minHeight", "orientation", "maxRotationSpeed"}) (void)e.Number(key, false, -1e9, 1e9);
      for (const char* key : {"orientationType", "direction"}) (void)e.String(key, false, kMaxStringLen);
      (void)e.Bool("rotationAllowed", false);
      for (const char* key : {"trajectory", "corridor"}) {
        if (e.Has(key) && !e.Raw(key, false).is_object()) throw Invalid{e.At(key), "must be an object, got " + TypeOf(e.Raw(key, false))};
      }
      CannotUse(e, {"maxHeight", "minHeight", "orientation", "orientationType", "direction", "maxRotationSpeed", "trajectory", "corridor"},
                "edgeId", edge.edge_id, unusable);
      if (e.Has("rotationAllowed") && !e.Raw("rotationAllowed", false).get<bool>()) {
        unusable.push_back({{{"edgeId", edge.edge_id}, {"field", e.At("rotationAllowed")}},
                            "field \"" + e.At("rotationAllowed") + "\": false cannot be honoured (the planned path turns the heading towards each node's theta)"});
      }
      const json& actions = e.Array("actions", true, kMaxEdgeActions);
      edge.actions = ReadActions(actions, e.At("actions"));
      e.Finish();
      order.edges.push_back(std::move(edge));
    }
    top.Finish();
  } catch (const Invalid& e) {
    return Rejection{ValidationError(e, "order", message)};
  }

  // Semantics (6.6.1): a well-formed order this vehicle cannot take.
  const std::vector<std::pair<std::string, std::string>> order_refs{{"orderId", order.order_id},
                                                                     {"orderUpdateId", std::to_string(order.order_update_id)}};
  auto fail = [&](std::vector<std::pair<std::string, std::string>> refs, const std::string& message) {
    unusable.push_back({std::move(refs), message});
  };
  if (order.nodes.empty()) fail({{"field", "/nodes"}}, "an order needs at least one node");
  if (!order.nodes.empty() && order.edges.size() != order.nodes.size() - 1) {
    fail({{"field", "/edges"}}, "an order with " + std::to_string(order.nodes.size()) + " nodes needs " + std::to_string(order.nodes.size() - 1) +
                                    " edges, got " + std::to_string(order.edges.size()));
  }
  bool horizon_started = false;
  for (std::size_t i = 0; i < order.nodes.size(); ++i) {
    const Node& n = order.nodes[i];
    const std::string at = "/nodes/" + std::to_string(i);
    if (i > 0 && n.sequence_id != order.nodes[0].sequence_id + 2 * i) {
      fail({{"nodeId", n.node_id}, {"field", at + "/sequenceId"}},
           "node sequenceIds must run 2 apart with the edges' in between (expected " + std::to_string(order.nodes[0].sequence_id + 2 * i) + ", got " +
               std::to_string(n.sequence_id) + ")");
    }
    if (i == 0 && n.sequence_id % 2 != 0) {
      fail({{"nodeId", n.node_id}, {"field", at + "/sequenceId"}}, "node sequenceIds are even (the first node of an order is 0, its edges odd), got " + std::to_string(n.sequence_id));
    }
    if (!n.released) horizon_started = true;
    else if (horizon_started) fail({{"nodeId", n.node_id}, {"field", at + "/released"}}, "a released node may not follow an unreleased one");
    if (i == 0 && !n.released) fail({{"nodeId", n.node_id}, {"field", at + "/released"}}, "the first node of an order must be released");
    if (!n.position) {
      fail({{"nodeId", n.node_id}, {"field", at + "/nodePosition"}}, "every node needs a nodePosition: this vehicle navigates freely and does not localise on node tags");
    } else if (n.position->map_id != self.map_id) {
      fail({{"nodeId", n.node_id}, {"field", at + "/nodePosition/mapId"}}, "unknown map \"" + n.position->map_id + "\": this vehicle drives on map \"" + self.map_id + "\"");
    }
    for (std::size_t k = 0; k < n.actions.size(); ++k) {
      fail({{"nodeId", n.node_id}, {"actionId", n.actions[k].action_id}, {"actionType", n.actions[k].action_type}},
           "action \"" + n.actions[k].action_type + "\" cannot be performed on a node by this vehicle (it has no node actions)");
    }
  }
  horizon_started = false;
  for (std::size_t i = 0; i < order.edges.size() && i + 1 < order.nodes.size() + 1; ++i) {
    const Edge& e = order.edges[i];
    const std::string at = "/edges/" + std::to_string(i);
    if (e.sequence_id != order.nodes[0].sequence_id + 2 * i + 1) {
      fail({{"edgeId", e.edge_id}, {"field", at + "/sequenceId"}},
           "edge sequenceIds lie between their nodes' (expected " + std::to_string(order.nodes[0].sequence_id + 2 * i + 1) + ", got " + std::to_string(e.sequence_id) + ")");
    }
    if (i + 1 < order.nodes.size()) {
      if (e.start_node_id != order.nodes[i].node_id) {
        fail({{"edgeId", e.edge_id}, {"field", at + "/startNodeId"}}, "edge " + std::to_string(i) + " must start at node \"" + order.nodes[i].node_id + "\", got \"" + e.start_node_id + "\"");
      }
      if (e.end_node_id != order.nodes[i + 1].node_id) {
        fail({{"edgeId", e.edge_id}, {"field", at + "/endNodeId"}}, "edge " + std::to_string(i) + " must end at node \"" + order.nodes[i + 1].node_id + "\", got \"" + e.end_node_id + "\"");
      }
      if (e.released && !(order.nodes[i].released && order.nodes[i + 1].released)) {
        fail({{"edgeId", e.edge_id}, {"field", at + "/released"}}, "an edge can be released only if both its nodes are");
      }
      if (!e.released && order.nodes[i + 1].released) {
        fail({{"edgeId", e.edge_id}, {"field", at + "/released"}}, "a released node may not follow an unreleased edge");
      }
    }
    if (!e.released) horizon_started = true;
    else if (horizon_started) fail({{"edgeId", e.edge_id}, {"field", at + "/released"}}, "a released edge may not follow an unreleased one");
    for (std::size_t k = 0; k < e.actions.size(); ++k) {
      fail({{"edgeId", e.edge_id}, {"actionId", e.actions[k].action_id}, {"actionType", e.actions[k].action_type}},
           "action \"" + e.actions[k].action_type + "\" cannot be performed on an edge by this vehicle (it has no edge actions)");
    }
  }
  if (!unusable.empty()) {
    Rejection out;
    for (auto& u : unusable) {
      VdaError err{"orderError", "WARNING", {{"topic", "order"}, {"headerId", std::to_string(order.header.header_id)}}, u.message,
                   "the order was not taken; the vehicle keeps its previous order"};
      err.references.insert(err.references.end(), order_refs.begin(), order_refs.end());
      err.references.insert(err.references.end(), u.references.begin(), u.references.end());
      out.push_back(std::move(err));
      if (out.size() >= 8) break;  // enough to fix the order; state.errors stays small
    }
    return out;
  }
  return order;
}

std::variant<InstantActions, Rejection> ParseInstantActions(std::string_view payload, const VehicleIdentity& self) {
  json message;
  InstantActions out;
  try {
    message = ParsePayload(payload);
    Fields top(message, "");
    out.header = ReadHeader(top, self);
    const json& actions = top.Array("actions", true, kMaxInstantActions);
    out.actions = ReadActions(actions, "/actions");
    top.Finish();
    std::set<std::string> ids;
    for (std::size_t i = 0; i < out.actions.size(); ++i) {
      if (!ids.insert(out.actions[i].action_id).second) {
        throw Invalid{"/actions/" + std::to_string(i) + "/actionId", "repeats actionId \"" + out.actions[i].action_id + "\" of this message"};
      }
    }
  } catch (const Invalid& e) {
    return Rejection{ValidationError(e, "instantActions", message)};
  }
  return out;
}

std::string FormatTimestamp(std::int64_t unix_ms) {
  const std::time_t secs = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  const std::size_t n = std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%.*s.%03dZ", static_cast<int>(n), buf, static_cast<int>(unix_ms % 1000));
  return out;
}

}  // namespace mecanumd::fleet
