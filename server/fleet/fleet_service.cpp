#include "server/fleet/fleet_service.hpp"

#include "core/fleet/vda_messages.hpp"
#include "core/kinematics/feasible_region.hpp"
#include "core/loop/control_loop.hpp"
#include "core/loop/names.hpp"
#include "server/command_service.hpp"
#include "server/config_store.hpp"
#include "server/motion_service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace mecanumd::server {

using nlohmann::json;
using namespace std::chrono_literals;
using fleet::ActionStatus;
using fleet::VdaError;

namespace {

constexpr auto kTick = 50ms;                 // the fleet thread's period
constexpr auto kMinStateInterval = 100ms;    // factsheet minStateInterval
constexpr double kCornerToleranceMax_m = 0.05;
constexpr std::size_t kMaxLiveErrors = 8;

std::int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

bool AtRest(const Telemetry& t) { return t.mode != Mode::kMoving && t.mode != Mode::kStopping; }

// Why a planned motion ended, as the state's error.
std::pair<std::string, std::string> InterruptionOf(Reason r) {
  switch (r) {
    case Reason::kEStopLatched: return {"eStopActivated", "the e-stop was latched while driving the order"};
    case Reason::kDriveFault: return {"driveFault", "a drive fault stopped the order"};
    case Reason::kPlanTrackingError: return {"trackingError", "the vehicle left the planned path's error bound (progress monitor)"};
    case Reason::kPlanNoProgress: return {"noProgressError", "the vehicle did not settle on the node in time (progress monitor)"};
    case Reason::kShutdown: return {"shutdown", "mecanumd is shutting down"};
    default: return {"localOperatorOverride", "a local operator (REST, WebSocket or dashboard) took over the motion"};
  }
}

}  // namespace

FleetService::FleetService(const RobotConfig& config, ControlLoop& loop, CommandService& commands, ConfigStore& store,
                           std::optional<std::string> password)
    : config_(config),
      loop_(loop),
      commands_(commands),
      store_(store),
      prefix_(config.fleet.interface_name + "/" + fleet::kMajorVersionTopic + "/" + config.fleet.manufacturer + "/" + config.fleet.serial_number + "/"),
      identity_{config.fleet.manufacturer, config.fleet.serial_number, config.fleet.map_id},
      order_(fleet::Tolerances{config.fleet.deviation_xy_m, config.fleet.deviation_theta_rad}) {
  MqttOptions o;
  try {
    o.broker = ParseBrokerUrl(config.fleet.broker);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("fleet.broker ") + e.what());
  }
  // Whoever can publish on this robot's order topic can move it: say so when
  // that is anyone on the network (no TLS, no credentials, not loopback).
  const bool loopback = o.broker.host == "127.0.0.1" || o.broker.host == "localhost" || o.broker.host == "::1";
  if (!loopback && !o.broker.tls && !config.fleet.username) {
    spdlog::warn("fleet: broker {} without TLS or credentials: any host that reaches it can send this robot orders "
                 "(use mqtts:// with a username and a broker ACL; docs/fleet.md, Security)",
                 config.fleet.broker);
  }
  o.client_id = config.fleet.client_id.empty() ? config.fleet.manufacturer + "-" + config.fleet.serial_number : config.fleet.client_id;
  o.username = config.fleet.username;
  o.password = std::move(password);
  o.ca_file = config.fleet.ca_file;
  o.cert_file = config.fleet.cert_file;
  o.key_file = config.fleet.key_file;
  o.keepalive_s = config.fleet.keepalive_s;
  o.reconnect_min_s = config.fleet.reconnect_min_s;
  o.reconnect_max_s = config.fleet.reconnect_max_s;
  o.will_topic = Topic("connection");
  o.will_payload = fleet::ConnectionJson(Header(connection_id_), "CONNECTIONBROKEN").dump();
  o.subscriptions = {Topic("order"), Topic("instantActions")};
  o.max_payload_bytes = fleet::kMaxMessageBytes;
  mqtt_ = std::make_unique<MqttClient>(std::move(o), [this] {
    PublishConnection("ONLINE");
    force_state_ = true;
  });
  const auto kinematics = store_.kinematics();
  for (const PlanarVelocity& p : FeasibleRegion(*kinematics, 0.0)) speed_max_m_s_ = std::max(speed_max_m_s_, std::hypot(p.vx_m_s, p.vy_m_s));
}

FleetService::~FleetService() { Stop(); }

std::string FleetService::Topic(const char* name) const { return prefix_ + name; }

fleet::HeaderFields FleetService::Header(std::atomic<std::uint32_t>& counter) const {
  return {counter.fetch_add(1), fleet::FormatTimestamp(NowUnixMs()), config_.fleet.manufacturer, config_.fleet.serial_number};
}

void FleetService::Start() {
  mqtt_->Start();
  if (const std::string error = mqtt_->stats().last_error; !error.empty()) spdlog::warn("fleet: {} (retrying with backoff)", error);
  spdlog::info("fleet: VDA 5050 {} on {} as {}* (client id {})", fleet::kProtocolVersion, config_.fleet.broker, prefix_,
               config_.fleet.client_id.empty() ? config_.fleet.manufacturer + "-" + config_.fleet.serial_number : config_.fleet.client_id);
  thread_ = std::thread([this] { Run(); });
}

void FleetService::Stop() {
  if (stop_.exchange(true)) return;
  if (thread_.joinable()) thread_.join();
  mqtt_->Stop(Topic("connection"), fleet::ConnectionJson(Header(connection_id_), "OFFLINE").dump());
}

void FleetService::PublishConnection(const char* state) {
  mqtt_->Publish(Topic("connection"), fleet::ConnectionJson(Header(connection_id_), state).dump(), 1, true);
}

void FleetService::Run() {
  auto next = Clock::now();
  while (!stop_) {
    try {
      Tick();
    } catch (const std::exception& e) {
      spdlog::error("fleet: {}", e.what());
    }
    next += kTick;
    const auto now = Clock::now();
    if (next < now) next = now;
    std::this_thread::sleep_until(next);
  }
}

std::string FleetService::CannotStart(const Telemetry& t) const {
  if (loop_.estop_latched() || t.estop) return "the e-stop is latched (safetyState.eStop); an order is not started until it is cleared";
  if (t.mode == Mode::kFault) return "a drive fault is active; an order is not started until it is cleared";
  if (operating_mode_ == fleet::OperatingMode::kManual) {
    return "a local operator is in control (operatingMode MANUAL); orders are taken again " + std::to_string(config_.fleet.local_hold_s) +
           " s after the last local motion command";
  }
  return "";
}

void FleetService::AddMessageError(VdaError error) { order_.AddOrderError(std::move(error)); }

void FleetService::NoteLocalOperator(Clock::time_point now) {
  last_local_ = now;
  local_seen_ = true;
}

void FleetService::UpdateOperatingMode(Clock::time_point now) {
  const bool local = local_seen_ && now - last_local_ < std::chrono::duration<double>(config_.fleet.local_hold_s);
  std::lock_guard lock(status_mutex_);
  operating_mode_ = local ? fleet::OperatingMode::kManual : fleet::OperatingMode::kAutomatic;
}

void FleetService::Tick() {
  const Telemetry t = loop_.ReadTelemetry();
  const auto now = Clock::now();

  // Who is in charge: a local motion command (not ours) makes the mode MANUAL for local_hold_s.
  if (t.command_kind != ActiveCommand::kNone && t.commander != kFleetSource) NoteLocalOperator(now);
  UpdateOperatingMode(now);

  for (MqttMessage& m : mqtt_->Drain()) {
    if (m.topic == Topic("order")) HandleOrder(m.payload, t);
    else if (m.topic == Topic("instantActions")) HandleInstantActions(m.payload, t);
  }
  const MqttStats stats = mqtt_->stats();
  if (stats.dropped > dropped_seen_) {
    AddMessageError({"messageDropped", "WARNING", {{"count", std::to_string(stats.dropped - dropped_seen_)}},
                     "incoming messages arrived faster than the vehicle reads them; the newest were dropped", "send again"});
    dropped_seen_ = stats.dropped;
  }

  if (have_pose_ && order_.Active()) order_.AddDistance(std::hypot(t.pose.x_m - last_pose_.x_m, t.pose.y_m - last_pose_.y_m));
  const Pose2d previous_pose = have_pose_ ? last_pose_ : t.pose;
  last_pose_ = t.pose;
  have_pose_ = true;

  MonitorPlan(t);
  order_.Advance(previous_pose, t.pose);
  DriveIfNeeded(t);

  // Actions that complete when the vehicle stands still.
  if (!waiting_for_rest_.empty() && AtRest(t) && plan_done_) {
    for (const std::string& id : waiting_for_rest_) order_.SetActionStatus(id, ActionStatus::kFinished);
    waiting_for_rest_.clear();
  }

  // Errors that last as long as their cause.
  live_errors_.clear();
  if (t.mode == Mode::kFault) {
    const auto kinematics = store_.kinematics();
    const std::string wheel = t.fault_wheel >= 0 && static_cast<std::size_t>(t.fault_wheel) < kinematics->wheel_count()
                                  ? kinematics->wheels()[static_cast<std::size_t>(t.fault_wheel)].name
                                  : std::string("unknown");
    live_errors_.push_back({"driveFault", "FATAL", {{"wheel", wheel}, {"fault", std::string(DriveFaultName(t.fault))}},
                            "drive fault on wheel " + wheel + ": " + std::string(DriveFaultName(t.fault)),
                            "clear it with POST /api/v1/faults/clear at the vehicle"});
  }
  if (!t.backend_ok) live_errors_.push_back({"driveBackend", "FATAL", {}, "the drive backend reports a failure", ""});

  // A state on every change (at most every minStateInterval), on request and
  // after a (re)connect, and at least every state_interval_s.
  const bool force = force_state_.exchange(false) || now - last_state_ >= std::chrono::duration<double>(config_.fleet.state_interval_s);
  if (force || now - last_state_ >= kMinStateInterval) PublishState(t, force);
  if (config_.fleet.visualization_hz > 0 && now - last_visualization_ >= std::chrono::duration<double>(1.0 / config_.fleet.visualization_hz)) {
    PublishVisualization(t);
    last_visualization_ = now;
  }
}

void FleetService::HandleOrder(const std::string& payload, const Telemetry& t) {
  auto parsed = fleet::ParseOrder(payload, identity_);
  if (auto* rejection = std::get_if<fleet::Rejection>(&parsed)) {
    for (VdaError& e : *rejection) AddMessageError(std::move(e));
    spdlog::warn("fleet: order refused: {}", order_.order_errors().back().description);
    return;
  }
  const fleet::Order& order = std::get<fleet::Order>(parsed);
  const bool is_new = order.order_id != order_.order_id() || order.order_update_id > order_.order_update_id();
  if (is_new) {
    // Nodes out of reach: the released nodes it would drive must plan from here (6.6.4.2).
    std::vector<fleet::Node> nodes = order.order_id == order_.order_id() ? order_.ReleasedAhead() : std::vector<fleet::Node>{};
    for (std::size_t i = 1; i < order.nodes.size() && order.nodes[i].released; ++i) nodes.push_back(order.nodes[i]);
    if (auto problem = PlanProblem(nodes)) {
      AddMessageError({"orderError", "WARNING",
                       {{"topic", "order"}, {"headerId", std::to_string(order.header.header_id)}, {"orderId", order.order_id},
                        {"orderUpdateId", std::to_string(order.order_update_id)}, {"field", "/nodes"}},
                       "the released nodes cannot be reached: " + *problem, "the order was not taken"});
      spdlog::warn("fleet: order {} refused: {}", order.order_id, *problem);
      return;
    }
  }
  auto result = order_.Accept(order, t.pose, CannotStart(t));
  if (result.outcome == fleet::OrderMachine::Outcome::kRejected) {
    spdlog::warn("fleet: order {} ({}) refused: {}", order.order_id, order.order_update_id, result.errors.front().description);
    return;
  }
  if (result.outcome == fleet::OrderMachine::Outcome::kIgnoredDuplicate) return;
  if (result.outcome == fleet::OrderMachine::Outcome::kAcceptedNew) plan_id_ = 0;  // nothing driven of this order yet
  spdlog::info("fleet: order {} update {} accepted ({} nodes to go)", order.order_id, order.order_update_id, order_.node_states().size());
}

void FleetService::HandleInstantActions(const std::string& payload, const Telemetry& t) {
  auto parsed = fleet::ParseInstantActions(payload, identity_);
  if (auto* rejection = std::get_if<fleet::Rejection>(&parsed)) {
    for (VdaError& e : *rejection) AddMessageError(std::move(e));
    return;
  }
  for (const fleet::Action& a : std::get<fleet::InstantActions>(parsed).actions) RunInstantAction(a, t);
  force_state_ = true;
}

void FleetService::StopMotion() {
  expected_stop_ = true;
  (void)commands_.Stop(kFleetSource);
}

void FleetService::RunInstantAction(const fleet::Action& a, const Telemetry& t) {
  auto fail = [&](const std::string& type, const std::string& text) {
    order_.AddAction(a, ActionStatus::kFailed).result = text;
    AddMessageError({type, "WARNING", {{"topic", "instantActions"}, {"actionId", a.action_id}, {"actionType", a.action_type}}, text, ""});
  };
  const std::string& type = a.action_type;
  if (type == "cancelOrder") {
    if (order_.node_states().empty()) return fail("noOrderToCancel", "there is no order to cancel");
    order_.AddAction(a, ActionStatus::kRunning);
    if (!plan_done_) StopMotion();
    plan_done_ = true;
    plan_id_ = 0;
    order_.ClearRoute();
    waiting_for_rest_.push_back(a.action_id);
  } else if (type == "startPause") {
    order_.AddAction(a, ActionStatus::kRunning);
    paused_ = true;
    if (!plan_done_) {
      StopMotion();
      plan_done_ = true;  // resumed by a new plan from where it stops
    }
    waiting_for_rest_.push_back(a.action_id);
  } else if (type == "stopPause") {
    paused_ = false;
    order_.AddAction(a, ActionStatus::kFinished);  // DriveIfNeeded resumes the base
  } else if (type == "stateRequest") {
    order_.AddAction(a, ActionStatus::kFinished);
    force_state_ = true;
  } else if (type == "factsheetRequest") {
    PublishFactsheet();
    order_.AddAction(a, ActionStatus::kFinished);
  } else if (type == "initPosition") {
    auto number = [&](const char* key) -> std::optional<double> {
      const json* v = a.Parameter(key);
      if (v == nullptr || !v->is_number() || !std::isfinite(v->get<double>())) return std::nullopt;
      return v->get<double>();
    };
    const auto x = number("x"), y = number("y"), theta = number("theta");
    const json* map = a.Parameter("mapId");
    const json* last = a.Parameter("lastNodeId");
    if (!x || !y || !theta) return fail("validationError", "initPosition needs the parameters x, y and theta as numbers");
    if (map == nullptr || !map->is_string() || map->get<std::string>() != config_.fleet.map_id) {
      return fail("validationError", "initPosition parameter mapId must be this vehicle's map \"" + config_.fleet.map_id + "\"");
    }
    if (last != nullptr && !last->is_string()) return fail("validationError", "initPosition parameter lastNodeId must be a string");
    if (!order_.node_states().empty() || !AtRest(t)) return fail("actionError", "initPosition is refused while an order runs or the vehicle moves");
    const auto r = commands_.OdometryReset(json{{"x", *x}, {"y", *y}, {"theta", *theta}}, kFleetSource);
    if (const auto* e = std::get_if<ApiError>(&r)) return fail("actionError", "initPosition: " + e->message);
    if (last != nullptr) order_.SetLastNode(last->get<std::string>());
    order_.AddAction(a, ActionStatus::kFinished);
  } else {
    fail("unsupportedActionError", "action type \"" + type + "\" is not supported by this vehicle (see the factsheet's agvActions)");
  }
}

void FleetService::Interrupt(const std::string& type, const std::string& level, const std::string& text) {
  VdaError e{type, level, {{"orderId", order_.order_id()}, {"lastNodeId", order_.last_node_id()}}, text,
             "the vehicle dropped the rest of the order; send a new order (or cancelOrder first)"};
  spdlog::warn("fleet: order {} stopped: {}", order_.order_id(), text);
  if (type == "localOperatorOverride") {
    // A local command that ended the order's plan (a stop too, which leaves no motion command
    // behind) is the local operator taking charge: the state reporting the drop says MANUAL.
    const auto now = Clock::now();
    NoteLocalOperator(now);
    UpdateOperatingMode(now);
  }
  order_.ClearRoute();
  AddMessageError(std::move(e));
  plan_done_ = true;
  plan_id_ = 0;
}

void FleetService::MonitorPlan(const Telemetry& t) {
  if (plan_done_ || plan_id_ == 0) return;
  if (t.plan.id < plan_id_) {
    // Not started yet, or refused by the loop (e-stop in between).
    if (t.plan_received_id >= plan_id_) Interrupt("eStopActivated", "WARNING", "the loop refused the order's motion");
    return;
  }
  if (t.plan.id > plan_id_) {
    Interrupt("localOperatorOverride", "WARNING", "a local operator started another planned motion");
    return;
  }
  switch (t.plan.state) {
    case PlanState::kRunning:
    case PlanState::kSettling:
    case PlanState::kNone:
      return;
    case PlanState::kCompleted:
      plan_done_ = true;
      order_.Advance(t.pose);
      return;
    case PlanState::kCancelled:
    case PlanState::kAborted: {
      plan_done_ = true;
      if (expected_stop_) return;
      const auto [type, text] = InterruptionOf(t.plan.end_reason);
      Interrupt(type, t.plan.end_reason == Reason::kDriveFault ? "FATAL" : "WARNING", text);
      return;
    }
  }
}

json FleetService::PathBody(const std::vector<fleet::Node>& nodes) const {
  json waypoints = json::array();
  double corner = kCornerToleranceMax_m;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    json w = {{"x_m", nodes[i].position->x}, {"y_m", nodes[i].position->y}};
    if (nodes[i].position->theta) w["theta_rad"] = *nodes[i].position->theta;
    waypoints.push_back(std::move(w));
    // A blended corner passes this close to its node: well inside the node's deviation range.
    if (i + 1 < nodes.size()) corner = std::min(corner, 0.4 * order_.DeviationXY(nodes[i]));
  }
  double speed_scale = 1.0;
  for (const fleet::Edge& e : order_.ReleasedEdgesAhead()) {
    if (e.max_speed_m_s && speed_max_m_s_ > 0) speed_scale = std::min(speed_scale, *e.max_speed_m_s / speed_max_m_s_);
  }
  speed_scale = std::clamp(speed_scale, 0.01, 1.0);
  return {{"waypoints", waypoints}, {"heading", "waypoints"}, {"corner_tolerance_m", corner}, {"speed_scale", speed_scale}};
}

std::optional<std::string> FleetService::PlanProblem(const std::vector<fleet::Node>& nodes) {
  if (nodes.empty()) return std::nullopt;
  const auto preview = commands_.motion().Preview(PathBody(nodes));
  if (const auto* e = std::get_if<ApiError>(&preview)) return e->message;
  return std::nullopt;
}

void FleetService::DriveIfNeeded(const Telemetry& t) {
  if (!plan_done_ || paused_) return;
  const std::vector<fleet::Node> ahead = order_.ReleasedAhead();
  if (ahead.empty()) return;
  if (plan_id_ != 0 && ahead.front().sequence_id <= plan_last_seq_ && !expected_stop_) {
    // The plan ended on its goal but a node on the way was not within its deviation range.
    Interrupt("nodeNotReached", "WARNING", "node \"" + ahead.front().node_id + "\" was not passed within its deviation range");
    return;
  }
  if (const std::string why = CannotStart(t); !why.empty()) {
    Interrupt(loop_.estop_latched() || t.estop ? "eStopActivated" : t.mode == Mode::kFault ? "driveFault" : "localOperatorOverride", "WARNING", why);
    return;
  }
  const auto reply = commands_.motion().Path(PathBody(ahead), kFleetSource, true);
  if (const auto* e = std::get_if<ApiError>(&reply)) {
    Interrupt("noRouteError", "WARNING", "the base cannot be driven: " + e->message);
    return;
  }
  plan_id_ = std::get<json>(reply).at("plan_id").get<std::uint64_t>();
  plan_last_seq_ = ahead.back().sequence_id;
  plan_done_ = false;
  expected_stop_ = false;
}

void FleetService::PublishState(const Telemetry& t, bool force) {
  fleet::StateInputs in;
  in.order = &order_;
  in.pose = t.pose;
  in.velocity = t.measured_twist;
  in.map_id = config_.fleet.map_id;
  in.driving = t.mode == Mode::kMoving || t.mode == Mode::kStopping;
  in.paused = paused_;
  {
    std::lock_guard lock(status_mutex_);
    in.operating_mode = operating_mode_;
  }
  in.estop = loop_.estop_latched() || t.estop ? "REMOTE" : "NONE";
  in.errors = live_errors_;
  // What a change means: everything but the header, the pose and the odometer.
  in.header = {0, "", config_.fleet.manufacturer, config_.fleet.serial_number};
  json probe = fleet::StateJson(in);
  for (const char* k : {"headerId", "timestamp", "agvPosition", "velocity", "distanceSinceLastNode"}) probe.erase(k);
  std::string signature = probe.dump();
  const auto now = Clock::now();
  if (!force && signature == last_signature_) return;
  in.header = Header(state_id_);
  json state = fleet::StateJson(in);
  mqtt_->Publish(Topic("state"), state.dump(), 0, false);
  last_signature_ = std::move(signature);
  last_state_ = now;
  std::lock_guard lock(status_mutex_);
  last_state_json_ = std::move(state);
}

void FleetService::PublishVisualization(const Telemetry& t) {
  mqtt_->Publish(Topic("visualization"), fleet::VisualizationJson(Header(visualization_id_), t.pose, t.measured_twist, config_.fleet.map_id, true).dump(), 0,
                 false);
}

void FleetService::PublishFactsheet() {
  fleet::FactsheetInputs in;
  in.header = Header(factsheet_id_);
  in.series_name = "mecanumd " + config_.name;
  in.series_description = config_.description;
  in.height_m = config_.fleet.height_m;
  in.wheel_width_m = config_.fleet.wheel_width_m;
  in.state_interval_s = config_.fleet.state_interval_s;
  in.visualization_interval_s = config_.fleet.visualization_hz > 0 ? 1.0 / config_.fleet.visualization_hz : 0.0;
  const RobotConfig live = store_.config();
  mqtt_->Publish(Topic("factsheet"), fleet::FactsheetJson(in, *store_.kinematics(), live.wheel_limits, live.limits).dump(), 0, false);
}

json FleetService::Status() const {
  const MqttStats s = mqtt_->stats();
  std::lock_guard lock(status_mutex_);
  return {{"enabled", true},
          {"broker", config_.fleet.broker},
          {"topic_prefix", prefix_},
          {"connected", s.connected},
          {"connection_state", s.connected ? "ONLINE" : "CONNECTIONBROKEN"},
          {"last_error", s.last_error.empty() ? json(nullptr) : json(s.last_error)},
          {"messages", {{"received", s.received}, {"dropped", s.dropped}, {"published", s.published}, {"publish_failed", s.publish_failed}}},
          {"connects", s.connects},
          {"operating_mode", fleet::OperatingModeName(operating_mode_)},
          {"state", last_state_json_.is_null() ? json(nullptr) : last_state_json_}};
}

}  // namespace mecanumd::server
