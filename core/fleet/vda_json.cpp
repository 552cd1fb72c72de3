#include "core/fleet/vda_json.hpp"

#include "core/kinematics/feasible_region.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mecanumd::fleet {

using nlohmann::json;

namespace {

json HeaderJson(const HeaderFields& h) {
  return {{"headerId", h.header_id}, {"timestamp", h.timestamp}, {"version", kProtocolVersion}, {"manufacturer", h.manufacturer},
          {"serialNumber", h.serial_number}};
}

json Position(const Pose2d& pose, const std::string& map_id, bool initialized) {
  return {{"x", pose.x_m}, {"y", pose.y_m}, {"theta", std::remainder(pose.theta_rad, 2.0 * M_PI)}, {"mapId", map_id}, {"positionInitialized", initialized}};
}

json Velocity(const BodyTwist& v) { return {{"vx", v.vx_m_s}, {"vy", v.vy_m_s}, {"omega", v.wz_rad_s}}; }

json NodeStateJson(const Node& n) {
  json j = {{"nodeId", n.node_id}, {"sequenceId", n.sequence_id}, {"released", n.released}};
  if (!n.description.empty()) j["nodeDescription"] = n.description;
  if (n.position) {
    j["nodePosition"] = {{"x", n.position->x}, {"y", n.position->y}, {"mapId", n.position->map_id}};
    if (n.position->theta) j["nodePosition"]["theta"] = *n.position->theta;
  }
  return j;
}

json EdgeStateJson(const Edge& e) {
  json j = {{"edgeId", e.edge_id}, {"sequenceId", e.sequence_id}, {"released", e.released}};
  if (!e.description.empty()) j["edgeDescription"] = e.description;
  return j;
}

// Largest |v| in the (vx, vy) cross-section at wz = 0 of the feasible region
// of `kinematics` (its wheel limits may stand for accelerations).
double MaxPlanarSpeed(const ChassisKinematics& kinematics) {
  double best = 0.0;
  for (const PlanarVelocity& p : FeasibleRegion(kinematics, 0.0)) best = std::max(best, std::hypot(p.vx_m_s, p.vy_m_s));
  return best;
}

// The same chassis with each wheel's limit replaced (an acceleration limit
// bounds the chassis acceleration exactly as a speed limit bounds its speed).
ChassisKinematics WithWheelLimits(const ChassisKinematics& kinematics, const std::vector<double>& limits) {
  std::vector<WheelSpec> wheels = kinematics.wheels();
  for (std::size_t i = 0; i < wheels.size(); ++i) wheels[i].max_wheel_speed_rad_s = limits[i];
  return ChassisKinematics(std::move(wheels));
}

}  // namespace

const char* OperatingModeName(OperatingMode m) {
  switch (m) {
    case OperatingMode::kAutomatic: return "AUTOMATIC";
    case OperatingMode::kSemiautomatic: return "SEMIAUTOMATIC";
    case OperatingMode::kManual: return "MANUAL";
    case OperatingMode::kService: return "SERVICE";
  }
  return "MANUAL";
}

json StateJson(const StateInputs& in) {
  const OrderMachine& o = *in.order;
  json nodes = json::array(), edges = json::array(), actions = json::array(), errors = json::array(), info = json::array();
  for (const Node& n : o.node_states()) nodes.push_back(NodeStateJson(n));
  for (const Edge& e : o.edge_states()) edges.push_back(EdgeStateJson(e));
  for (const ActionState& a : o.action_states()) {
    json j = {{"actionId", a.action_id}, {"actionType", a.action_type}, {"actionStatus", ActionStatusName(a.status)}};
    if (!a.description.empty()) j["actionDescription"] = a.description;
    if (!a.result.empty()) j["resultDescription"] = a.result;
    actions.push_back(std::move(j));
  }
  for (const VdaError& e : o.order_errors()) errors.push_back(ErrorToJson(e));
  for (const VdaError& e : in.errors) errors.push_back(ErrorToJson(e));
  for (const auto& [type, text] : in.information) info.push_back({{"infoType", type}, {"infoLevel", "INFO"}, {"infoDescription", text}});
  json j = HeaderJson(in.header);
  j.update({{"orderId", o.order_id()},
            {"orderUpdateId", o.order_update_id()},
            {"lastNodeId", o.last_node_id()},
            {"lastNodeSequenceId", o.last_node_sequence_id()},
            {"nodeStates", nodes},
            {"edgeStates", edges},
            {"driving", in.driving},
            {"paused", in.paused},
            {"newBaseRequest", o.NewBaseRequest()},
            {"distanceSinceLastNode", o.distance_since_last_node_m()},
            {"operatingMode", OperatingModeName(in.operating_mode)},
            {"agvPosition", Position(in.pose, in.map_id, in.position_initialized)},
            {"velocity", Velocity(in.velocity)},
            {"loads", json::array()},
            {"actionStates", actions},
            // No battery model: the simulated and CAN drives report none. The
            // schema requires the object; 100 % and not charging says "not limited".
            {"batteryState", {{"batteryCharge", 100.0}, {"charging", false}}},
            {"errors", errors},
            {"information", info},
            {"safetyState", {{"eStop", in.estop}, {"fieldViolation", false}}},
            {"maps", json::array({{{"mapId", in.map_id}, {"mapVersion", "1"}, {"mapStatus", "ENABLED"}}})}});
  return j;
}

json VisualizationJson(const HeaderFields& header, const Pose2d& pose, const BodyTwist& velocity, const std::string& map_id, bool position_initialized) {
  json j = HeaderJson(header);
  j["agvPosition"] = Position(pose, map_id, position_initialized);
  j["velocity"] = Velocity(velocity);
  return j;
}

json ConnectionJson(const HeaderFields& header, const std::string& connection_state) {
  json j = HeaderJson(header);
  j["connectionState"] = connection_state;
  return j;
}

json FactsheetJson(const FactsheetInputs& in, const ChassisKinematics& kinematics, const std::vector<WheelLimits>& wheel_limits,
                   const MotionLimits& motion_limits) {
  const std::size_t n = kinematics.wheel_count();
  std::vector<double> accel(n), decel(n, motion_limits.stop_decel_rad_s2);
  for (std::size_t i = 0; i < n; ++i) accel[i] = i < wheel_limits.size() ? wheel_limits[i].max_accel_rad_s2 : 0.0;
  const double speed_max = MaxPlanarSpeed(kinematics);
  const double accel_max = MaxPlanarSpeed(WithWheelLimits(kinematics, accel));
  const double decel_max = MaxPlanarSpeed(WithWheelLimits(kinematics, decel));
  const double wz_max = MaxTwistAlong(kinematics, BodyTwist{1.0, 0.0, 0.0}).scale;

  double min_x = std::numeric_limits<double>::max(), max_x = -min_x, min_y = min_x, max_y = -min_x;
  json wheels = json::array();
  for (const WheelSpec& w : kinematics.wheels()) {
    min_x = std::min(min_x, w.x_m - w.radius_m);
    max_x = std::max(max_x, w.x_m + w.radius_m);
    min_y = std::min(min_y, w.y_m - in.wheel_width_m / 2);
    max_y = std::max(max_y, w.y_m + in.wheel_width_m / 2);
    const bool mecanum = std::fabs(w.gamma_rad) > 1e-9;
    wheels.push_back({{"type", mecanum ? "MECANUM" : "FIXED"},
                      {"isActiveDriven", true},
                      {"isActiveSteered", false},
                      {"position", {{"x", w.x_m}, {"y", w.y_m}, {"theta", w.beta_rad}}},
                      {"diameter", 2.0 * w.radius_m},
                      {"width", in.wheel_width_m},
                      {"constraints", (mecanum ? "rollers at gamma " : "omniwheel, free rollers at gamma ") + std::to_string(w.gamma_rad * 180.0 / M_PI) +
                                          " deg; max wheel speed " + std::to_string(w.max_wheel_speed_rad_s) + " rad/s (" + w.name + ")"}});
  }
  const double length = max_x - min_x, width = max_y - min_y;
  json agv_actions = json::array();
  const std::pair<const char*, const char*> descriptions[] = {
      {"cancelOrder", "Stops the vehicle (planned stop) and deletes the order's remaining nodes and edges."},
      {"startPause", "Stops the vehicle; the order is kept and resumes with stopPause."},
      {"stopPause", "Resumes the paused order from where the vehicle stands."},
      {"stateRequest", "Publishes a state message now."},
      {"factsheetRequest", "Publishes this factsheet."},
      {"initPosition", "Sets the odometry pose (x, y, theta on mapId) and lastNodeId."}};
  for (const auto& [type, text] : descriptions) {
    // No "blockingTypes": the official 2.1.0 schema puts its enum on the array
    // itself, so no array validates; every blocking type is accepted.
    json a = {{"actionType", type}, {"actionDescription", text}, {"actionScopes", json::array({"INSTANT"})}};
    if (std::string(type) == "initPosition") {
      a["actionParameters"] = json::array({{{"key", "x"}, {"valueDataType", "NUMBER"}},
                                           {{"key", "y"}, {"valueDataType", "NUMBER"}},
                                           {{"key", "theta"}, {"valueDataType", "NUMBER"}},
                                           {{"key", "mapId"}, {"valueDataType", "STRING"}},
                                           {{"key", "lastNodeId"}, {"valueDataType", "STRING"}}});
    }
    agv_actions.push_back(std::move(a));
  }
  json optional_parameters = json::array({{{"parameter", "order.edges.maxSpeed"}, {"support", "SUPPORTED"}, {"description", "the whole base is planned at the lowest maxSpeed of its edges"}},
                                          {{"parameter", "order.edges.length"}, {"support", "SUPPORTED"}, {"description", "informative only"}},
                                          {{"parameter", "order.nodes.nodePosition"}, {"support", "REQUIRED"}, {"description", "the vehicle does not localise on node tags"}}});
  json j = {{"version", kProtocolVersion}, {"manufacturer", in.header.manufacturer}, {"serialNumber", in.header.serial_number}};
  j["headerId"] = in.header.header_id;
  j["timestamp"] = in.header.timestamp;
  j["typeSpecification"] = {{"seriesName", in.series_name},
                            {"seriesDescription", in.series_description},
                            {"agvKinematic", "OMNI"},
                            {"agvClass", "CARRIER"},
                            {"maxLoadMass", in.max_load_kg},
                            {"localizationTypes", json::array({"NATURAL"})},
                            {"navigationTypes", json::array({"AUTONOMOUS"})}};
  j["physicalParameters"] = {{"speedMin", 0.0},           {"speedMax", speed_max}, {"angularSpeedMin", 0.0}, {"angularSpeedMax", wz_max},
                             {"accelerationMax", accel_max}, {"decelerationMax", decel_max}, {"heightMin", in.height_m}, {"heightMax", in.height_m},
                             {"width", width},            {"length", length}};
  j["protocolLimits"] = {
      {"maxStringLens", {{"msgLen", kMaxMessageBytes}, {"topicSerialLen", kMaxIdLen}, {"topicElemLen", kMaxIdLen}, {"idLen", kMaxIdLen}, {"idNumericalOnly", false}, {"enumLen", 32}}},
      {"maxArrayLens",
       {{"order.nodes", kMaxOrderNodes}, {"order.edges", kMaxOrderEdges}, {"node.actions", 0}, {"edge.actions", 0}, {"actions.actionsParameters", kMaxActionParameters},
        {"instantActions", kMaxInstantActions}, {"trajectory.knotVector", 0}, {"trajectory.controlPoints", 0}, {"state.nodeStates", kMaxOrderNodes},
        {"state.edgeStates", kMaxOrderEdges}, {"state.loads", 0}, {"state.actionStates", kMaxActionStates}, {"state.errors", 24}, {"state.information", 4},
        {"error.errorReferences", 12}, {"information.infoReferences", 0}}},
      {"timing", {{"minOrderInterval", 0.1}, {"minStateInterval", 0.1}, {"defaultStateInterval", in.state_interval_s}, {"visualizationInterval", in.visualization_interval_s}}}};
  j["protocolFeatures"] = {{"optionalParameters", optional_parameters}, {"agvActions", agv_actions}};
  j["agvGeometry"] = {{"wheelDefinitions", wheels},
                      {"envelopes2d", json::array({{{"set", "wheels"},
                                                    {"description", "bounding box of the wheels (the chassis outline is not configured)"},
                                                    {"polygonPoints", json::array({{{"x", min_x}, {"y", min_y}}, {{"x", max_x}, {"y", min_y}}, {{"x", max_x}, {"y", max_y}}, {{"x", min_x}, {"y", max_y}}})}}})}};
  j["loadSpecification"] = {{"loadPositions", json::array()}, {"loadSets", json::array()}};
  return j;
}

}  // namespace mecanumd::fleet
