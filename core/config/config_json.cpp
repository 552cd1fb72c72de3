#include "core/config/config_json.hpp"

#include "core/drive/can/bus_load.hpp"
#include "core/drive/drive_kinds.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

namespace mecanumd {
namespace {

using nlohmann::json;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::string Got(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return " (got " + s + ")";
}

// Reads one JSON object, tracking its JSON pointer for messages and refusing
// fields it was not asked about.
class ObjectReader {
 public:
  ObjectReader(const json& j, std::string path, const std::string& source) : j_(j), path_(std::move(path)), source_(source) {
    if (!j_.is_object()) Fail(path_.empty() ? "/" : path_, "must be an object" + Got(j_));
  }

  [[noreturn]] void Fail(const std::string& path, const std::string& rule) const { throw ConfigError(source_, path, rule); }
  [[nodiscard]] std::string PathOf(const std::string& key) const { return path_ + "/" + key; }
  [[nodiscard]] bool Has(const std::string& key) const { return j_.contains(key); }
  [[nodiscard]] const json& Raw(const std::string& key) {
    seen_.insert(key);
    return j_.at(key);
  }

  void Number(const std::string& key, double& out, double lo, double hi, bool lo_open = false, bool required = false) {
    if (!Has(key)) {
      if (required) Fail(PathOf(key), "is required");
      return;
    }
    const json& v = Raw(key);
    if (!v.is_number()) Fail(PathOf(key), "must be a number" + Got(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(PathOf(key), "must be a finite number" + Got(v));
    const bool low_bad = lo_open ? !(d > lo) : !(d >= lo);
    if (low_bad || d > hi) {
      std::ostringstream os;
      if (lo_open && hi == INFINITY) os << "must be > " << lo;
      else if (hi == INFINITY) os << "must be >= " << lo;
      else if (lo_open) os << "must be > " << lo << " and <= " << hi;  // "between 0 and 10" would admit 0
      else os << "must be between " << lo << " and " << hi;
      Fail(PathOf(key), os.str() + Got(v));
    }
    out = d;
  }
  void Integer(const std::string& key, int& out, int lo, int hi) {
    if (!Has(key)) return;
    const json& v = Raw(key);
    if (!v.is_number_integer()) Fail(PathOf(key), "must be an integer" + Got(v));
    const auto i = v.get<long long>();
    if (i < lo || i > hi) Fail(PathOf(key), "must be between " + std::to_string(lo) + " and " + std::to_string(hi) + Got(v));
    out = static_cast<int>(i);
  }
  void Unsigned(const std::string& key, std::uint64_t& out) {
    if (!Has(key)) return;
    const json& v = Raw(key);
    if (!v.is_number_unsigned()) Fail(PathOf(key), "must be a non-negative integer" + Got(v));
    out = v.get<std::uint64_t>();
  }
  void Bool(const std::string& key, bool& out) {
    if (!Has(key)) return;
    const json& v = Raw(key);
    if (!v.is_boolean()) Fail(PathOf(key), "must be true or false" + Got(v));
    out = v.get<bool>();
  }
  void String(const std::string& key, std::string& out, bool required = false) {
    if (!Has(key)) {
      if (required) Fail(PathOf(key), "is required");
      return;
    }
    const json& v = Raw(key);
    if (!v.is_string()) Fail(PathOf(key), "must be a string" + Got(v));
    out = v.get<std::string>();
  }
  void OptionalString(const std::string& key, std::optional<std::string>& out) {
    if (!Has(key)) return;
    const json& v = Raw(key);
    if (v.is_null()) { out.reset(); return; }
    if (!v.is_string()) Fail(PathOf(key), "must be a string or null" + Got(v));
    out = v.get<std::string>();
  }
  void Strings(const std::string& key, std::vector<std::string>& out, std::string (*rule)(const std::string&)) {
    if (!Has(key)) return;
    const json& v = Raw(key);
    if (!v.is_array()) Fail(PathOf(key), "must be an array of strings" + Got(v));
    if (v.size() > 64) Fail(PathOf(key), "must have at most 64 entries (got " + std::to_string(v.size()) + ")");
    std::vector<std::string> items;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string at = PathOf(key) + "/" + std::to_string(i);
      if (!v[i].is_string()) Fail(at, "must be a string" + Got(v[i]));
      const std::string item = v[i].get<std::string>();
      if (const std::string broken = rule(item); !broken.empty()) Fail(at, broken + Got(v[i]));
      items.push_back(item);
    }
    out = std::move(items);
  }
  void OptionalInteger(const std::string& key, std::optional<int>& out, int lo, int hi) {
    if (!Has(key)) return;
    if (Raw(key).is_null()) { out.reset(); return; }
    int v = 0;
    Integer(key, v, lo, hi);
    out = v;
  }
  void Finish() const {
    for (const auto& [k, v] : j_.items()) {
      if (!seen_.count(k)) Fail(PathOf(k), "unknown field");
    }
  }

  const std::string& path() const { return path_; }
  const std::string& source() const { return source_; }

 private:
  const json& j_;
  std::string path_;
  const std::string& source_;
  std::set<std::string> seen_;
};

void ReadWheel(ObjectReader& r, WheelSpec& w, WheelLimits& lim) {
  r.String("name", w.name, true);
  double beta_deg = w.beta_rad * kDegPerRad;
  double gamma_deg = w.gamma_rad * kDegPerRad;
  r.Number("x_m", w.x_m, -100, 100, false, true);
  r.Number("y_m", w.y_m, -100, 100, false, true);
  r.Number("beta_deg", beta_deg, -360, 360);
  r.Number("gamma_deg", gamma_deg, -89, 89, false, true);
  r.Number("radius_m", w.radius_m, 0, 10, true, true);
  r.Number("max_wheel_speed_rad_s", w.max_wheel_speed_rad_s, 0, 100000, true, true);
  r.Number("max_accel_rad_s2", lim.max_accel_rad_s2, 0, 1e7, true);
  w.beta_rad = beta_deg / kDegPerRad;
  w.gamma_rad = gamma_deg / kDegPerRad;
  r.Finish();
}

// The faults a scripted /drive/sim/faults entry may name (kCommTimeout is the
// bus's, not the simulator's).
constexpr std::pair<DriveFault, const char*> kScriptedFaultNames[] = {
    {DriveFault::kDriveError, "drive_error"}, {DriveFault::kStalled, "stalled"}, {DriveFault::kEncoderFrozen, "encoder_frozen"}};

// Wrong feedback the simulator can report (the loop must catch it).
constexpr std::pair<SimFeedbackCorruption, const char*> kCorruptionNames[] = {
    {SimFeedbackCorruption::kNanSpeed, "nan_speed"},
    {SimFeedbackCorruption::kImpossibleSpeed, "impossible_speed"},
    {SimFeedbackCorruption::kNanPosition, "nan_position"}};

const char* ScriptedFaultName(const SimScriptedFault& f) {
  if (f.corruption != SimFeedbackCorruption::kNone) {
    for (const auto& [corruption, name] : kCorruptionNames) {
      if (corruption == f.corruption) return name;
    }
  }
  for (const auto& [fault, name] : kScriptedFaultNames) {
    if (fault == f.fault) return name;
  }
  return "";
}

void ReadScriptedFault(ObjectReader& r, const std::vector<WheelSpec>& wheels, SimScriptedFault& out) {
  std::string wheel;
  r.String("wheel", wheel, true);
  const auto it = std::find_if(wheels.begin(), wheels.end(), [&](const WheelSpec& w) { return w.name == wheel; });
  if (it == wheels.end()) {
    std::string names;
    for (const WheelSpec& w : wheels) names += (names.empty() ? "" : ", ") + w.name;
    r.Fail(r.PathOf("wheel"), "must name a wheel (" + names + ")" + Got(json(wheel)));
  }
  out.wheel = WheelIndex{static_cast<std::uint8_t>(it - wheels.begin())};
  std::string fault;
  r.String("fault", fault, true);
  const auto f = std::find_if(std::begin(kScriptedFaultNames), std::end(kScriptedFaultNames),
                              [&](const auto& entry) { return fault == entry.second; });
  const auto c = std::find_if(std::begin(kCorruptionNames), std::end(kCorruptionNames),
                              [&](const auto& entry) { return fault == entry.second; });
  if (f != std::end(kScriptedFaultNames)) {
    out.fault = f->first;
  } else if (c != std::end(kCorruptionNames)) {
    out.fault = DriveFault::kNone;
    out.corruption = c->first;
  } else {
    r.Fail(r.PathOf("fault"),
           "must be one of drive_error, stalled, encoder_frozen, nan_speed, impossible_speed, nan_position" + Got(json(fault)));
  }
  r.Number("at_s", out.at_s, 0, INFINITY, false, true);
  r.Bool("persistent", out.persistent);
  r.Finish();
}

// /drive/sim/inverted_wheels: wheel names, each at most once.
void ReadInvertedWheels(ObjectReader& r, const std::vector<WheelSpec>& wheels, std::vector<WheelIndex>& out) {
  const std::string path = r.PathOf("inverted_wheels");
  const json& list = r.Raw("inverted_wheels");
  if (!list.is_array()) r.Fail(path, "must be an array of wheel names" + Got(list));
  out.clear();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string item_path = path + "/" + std::to_string(i);
    if (!list[i].is_string()) r.Fail(item_path, "must be a wheel name (a string)" + Got(list[i]));
    const std::string& name = list[i].get_ref<const std::string&>();
    const auto it = std::find_if(wheels.begin(), wheels.end(), [&](const WheelSpec& w) { return w.name == name; });
    if (it == wheels.end()) {
      std::string names;
      for (const WheelSpec& w : wheels) names += (names.empty() ? "" : ", ") + w.name;
      r.Fail(item_path, "must name a wheel (" + names + ")" + Got(list[i]));
    }
    const WheelIndex index{static_cast<std::uint8_t>(it - wheels.begin())};
    if (std::find(out.begin(), out.end(), index) != out.end()) r.Fail(item_path, "names a wheel already listed" + Got(list[i]));
    out.push_back(index);
  }
}

// /drive/socketcan: the bus, the protocol and one entry per wheel; then the
// bus-load rule (frames/s x worst-case frame bits <= 80% of the bitrate).
void ReadSocketCan(ObjectReader& d, RobotConfig& c) {
  ObjectReader s(d.Raw("socketcan"), "/drive/socketcan", d.source());
  SocketCanSettings& sc = c.drive.socketcan;
  s.String("interface", sc.interface);
  if (sc.interface.empty() || sc.interface.size() > 15) {
    s.Fail("/drive/socketcan/interface", "must be a network interface name of 1 to 15 characters" + Got(json(sc.interface)));
  }
  s.Integer("bitrate", sc.bitrate, 10000, 1000000);
  s.Number("can_rate_hz", sc.can_rate_hz, 0, 5000, true);
  std::string protocol = sc.protocol == CanProtocol::kOdrive ? "odrive" : "cia402";
  s.String("protocol", protocol);
  if (protocol == "odrive") sc.protocol = CanProtocol::kOdrive;
  else if (protocol == "cia402") sc.protocol = CanProtocol::kCia402;
  else s.Fail("/drive/socketcan/protocol", "must be \"odrive\" or \"cia402\"" + Got(json(protocol)));
  std::string firmware = sc.odrive_firmware == OdriveFirmware::k05 ? "0.5" : "0.6";
  s.String("odrive_firmware", firmware);
  if (firmware == "0.5") sc.odrive_firmware = OdriveFirmware::k05;
  else if (firmware == "0.6") sc.odrive_firmware = OdriveFirmware::k06;
  else s.Fail("/drive/socketcan/odrive_firmware", "must be \"0.5\" (ODrive v3, 0.5.x) or \"0.6\" (0.6.x)" + Got(json(firmware)));
  s.Bool("odrive_vel_ramp", sc.odrive_vel_ramp);
  s.Bool("odrive_request_encoder", sc.odrive_request_encoder);
  s.Number("heartbeat_period_s", sc.heartbeat_period_s, 0.001, 10);
  s.Integer("heartbeat_lost_periods", sc.heartbeat_lost_periods, 2, 100);
  s.Integer("stale_feedback_cycles", sc.stale_feedback_cycles, 1, 1000);
  s.Number("drive_watchdog_s", sc.drive_watchdog_s, 0.001, 60);
  s.Integer("controller_node_id", sc.controller_node_id, 1, 127);
  s.Number("controller_heartbeat_s", sc.controller_heartbeat_s, 0.001, 10);
  s.Number("startup_timeout_s", sc.startup_timeout_s, 0, 600, true);
  s.Number("reset_timeout_s", sc.reset_timeout_s, 0, 600, true);
  s.Integer("max_tx_failure_cycles", sc.max_tx_failure_cycles, 1, 100000);
  s.Number("standstill_rad_s", sc.standstill_rad_s, 0, 1000, true);
  if (!s.Has("wheels")) s.Fail("/drive/socketcan/wheels", "is required (one entry per wheel, in /wheels order)");
  const json& wheels = s.Raw("wheels");
  if (!wheels.is_array() || wheels.size() != c.wheels.size()) {
    s.Fail("/drive/socketcan/wheels", "must be an array with one entry per wheel (" + std::to_string(c.wheels.size()) +
                                          "), in /wheels order" + Got(wheels));
  }
  const int max_node = sc.protocol == CanProtocol::kOdrive ? 63 : 127;
  const int min_node = sc.protocol == CanProtocol::kOdrive ? 0 : 1;
  sc.wheels.assign(wheels.size(), CanWheelSettings{});
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    const std::string path = "/drive/socketcan/wheels/" + std::to_string(i);
    ObjectReader w(wheels[i], path, d.source());
    CanWheelSettings& cw = sc.wheels[i];
    if (!w.Has("node_id")) w.Fail(path + "/node_id", "is required");
    w.Integer("node_id", cw.node_id, min_node, max_node);
    w.Number("gear_ratio", cw.gear_ratio, 0, 1e6, true);
    w.Integer("direction", cw.direction, -1, 1);
    if (cw.direction == 0) w.Fail(path + "/direction", "must be 1 or -1 (got 0)");
    w.Number("velocity_units_per_turn_s", cw.velocity_units_per_turn_s, 0, 1e9, true);
    w.Number("counts_per_turn", cw.counts_per_turn, 0, 1e9, true);
    w.Finish();
    for (std::size_t k = 0; k < i; ++k) {
      if (sc.wheels[k].node_id == cw.node_id) {
        w.Fail(path + "/node_id", "must differ from every other wheel's (wheel " + std::to_string(k) + " has " +
                                      std::to_string(cw.node_id) + ")");
      }
    }
    if (sc.protocol == CanProtocol::kCia402 && cw.node_id == sc.controller_node_id) {
      w.Fail(path + "/node_id", "must differ from /drive/socketcan/controller_node_id (" +
                                    std::to_string(sc.controller_node_id) + ")");
    }
  }
  s.Finish();
  if (c.drive.kind != "socketcan") return;
  const double ratio = c.loop.rate_hz / sc.can_rate_hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 || std::round(ratio) < 1) {
    std::ostringstream os;
    os << "must divide /loop/rate_hz (" << c.loop.rate_hz << ") a whole number of times (got " << sc.can_rate_hz << ")";
    s.Fail("/drive/socketcan/can_rate_hz", os.str());
  }
  if (sc.controller_heartbeat_s < 1.0 / sc.can_rate_hz - 1e-12 || 2 * sc.controller_heartbeat_s >= sc.drive_watchdog_s) {
    std::ostringstream os;
    os << "the drives' watchdog must be more than twice /drive/socketcan/controller_heartbeat_s ("
       << sc.controller_heartbeat_s << " s), itself at least one CAN period, so that one lost heartbeat does not stop the robot (got "
       << sc.drive_watchdog_s << " s)";
    s.Fail("/drive/socketcan/drive_watchdog_s", os.str());
  }
  const can::BusLoad load = can::ComputeBusLoad(sc, c.wheels.size());
  if (load.load > can::kMaxBusLoad) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << "bus load " << load.load * 100 << "% exceeds 80% (" << load.frames_per_s << " frames/s, " << load.bits_per_s / 1000
       << " kbit/s worst case on a " << sc.bitrate / 1000 << " kbit/s bus): lower can_rate_hz or raise the bitrate";
    s.Fail("/drive/socketcan/can_rate_hz", os.str());
  }
}

void Validate(const RobotConfig& c, const std::string& source) {
  try {
    ValidateLayout(c.wheels);
  } catch (const LayoutError& e) {
    // ValidateLayout's message starts with "wheels[i] (name): field: "; keep
    // the part after the field, and build the JSON path.
    std::string rule = e.what();
    std::string path = "/wheels";
    if (e.wheel_index >= 0) {
      path += "/" + std::to_string(e.wheel_index) + "/" + e.field;
      const std::string marker = e.field + ": ";
      const auto pos = rule.find(marker);
      if (pos != std::string::npos) rule = rule.substr(pos + marker.size());
      rule += " (wheel \"" + c.wheels[static_cast<std::size_t>(e.wheel_index)].name + "\")";
    } else if (rule.rfind("wheels: ", 0) == 0) {
      rule = rule.substr(8);
    }
    throw ConfigError(source, path, rule);
  }
  if (c.server.port == c.server.ws_port) {
    throw ConfigError(source, "/server/ws_port", "must differ from /server/port (both " + std::to_string(c.server.port) + ")");
  }
}

}  // namespace

RobotConfig ConfigFromJson(const json& j, const std::string& source) {
  RobotConfig c;
  ObjectReader top(j, "", source);
  top.String("name", c.name);
  top.String("description", c.description);
  if (!top.Has("wheels")) top.Fail("/wheels", "is required");
  const json& wheels = top.Raw("wheels");
  if (!wheels.is_array()) top.Fail("/wheels", "must be an array of wheel objects" + Got(wheels));
  if (wheels.size() < kMinWheels || wheels.size() > kMaxWheels) {
    top.Fail("/wheels", "must list between " + std::to_string(kMinWheels) + " and " + std::to_string(kMaxWheels) +
                            " wheels (got " + std::to_string(wheels.size()) + ")");
  }
  c.wheels.resize(wheels.size());
  c.wheel_limits.resize(wheels.size());
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    ObjectReader w(wheels[i], "/wheels/" + std::to_string(i), source);
    ReadWheel(w, c.wheels[i], c.wheel_limits[i]);
  }
  if (top.Has("limits")) {
    ObjectReader l(top.Raw("limits"), "/limits", source);
    l.Number("stop_decel_rad_s2", c.limits.stop_decel_rad_s2, 0, 1e7, true);
    l.Number("estop_decel_rad_s2", c.limits.estop_decel_rad_s2, 0, 1e7, true);
    l.Number("watchdog_s", c.limits.watchdog_s, 0, 60, true);
    l.Finish();
  }
  if (top.Has("loop")) {
    ObjectReader l(top.Raw("loop"), "/loop", source);
    l.Number("rate_hz", c.loop.rate_hz, 50, 5000);
    if (l.Has("realtime")) {
      ObjectReader rt(l.Raw("realtime"), "/loop/realtime", source);
      rt.Bool("enabled", c.loop.realtime.enabled);
      rt.Integer("priority", c.loop.realtime.priority, 1, 99);
      rt.OptionalInteger("cpu", c.loop.realtime.cpu, 0, 1023);
      rt.Finish();
    }
    l.Finish();
  }
  if (top.Has("drive")) {
    ObjectReader d(top.Raw("drive"), "/drive", source);
    d.String("kind", c.drive.kind);
    if (!FindDriveKind(c.drive.kind)) d.Fail("/drive/kind", "must be one of " + DriveKindList() + " (got \"" + c.drive.kind + "\")");
    if (d.Has("socketcan")) ReadSocketCan(d, c);
    if (c.drive.kind == "socketcan" && !d.Has("socketcan")) d.Fail("/drive/socketcan", "is required when /drive/kind is \"socketcan\"");
    if (d.Has("sim")) {
      ObjectReader s(d.Raw("sim"), "/drive/sim", source);
      s.Number("time_constant_s", c.drive.sim.time_constant_s, 0, 10);
      s.Number("max_accel_rad_s2", c.drive.sim.max_accel_rad_s2, 0, 1e7, true);
      s.Integer("encoder_counts_per_rev", c.drive.sim.encoder_counts_per_rev, 0, 1 << 24);
      s.Number("noise_rad_s", c.drive.sim.noise_rad_s, 0, 1000);
      s.Unsigned("seed", c.drive.sim.seed);
      s.Number("enable_delay_s", c.drive.sim.enable_delay_s, 0, 60);
      s.Number("activate_timeout_s", c.drive.sim.activate_timeout_s, 0, 60, true);
      if (s.Has("faults")) {
        const json& faults = s.Raw("faults");
        if (!faults.is_array()) s.Fail("/drive/sim/faults", "must be an array of fault objects" + Got(faults));
        c.drive.sim.faults.resize(faults.size());
        for (std::size_t i = 0; i < faults.size(); ++i) {
          ObjectReader f(faults[i], "/drive/sim/faults/" + std::to_string(i), source);
          ReadScriptedFault(f, c.wheels, c.drive.sim.faults[i]);
        }
      }
      if (s.Has("inverted_wheels")) ReadInvertedWheels(s, c.wheels, c.drive.sim.inverted_wheels);
      s.Finish();
    }
    d.Finish();
  }
  if (top.Has("server")) {
    ObjectReader s(top.Raw("server"), "/server", source);
    s.String("bind", c.server.bind);
    s.Integer("port", c.server.port, 0, 65535);
    s.Integer("ws_port", c.server.ws_port, 0, 65535);
    s.OptionalString("token", c.server.token);
    if (c.server.token && c.server.token->empty()) s.Fail("/server/token", "must not be empty (use null for no token)");
    s.Bool("allow_remote_without_token", c.server.allow_remote_without_token);
    s.Bool("protect_reads", c.server.protect_reads);
    s.String("web_root", c.server.web_root);
    s.String("log_level", c.server.log_level);
    s.Strings("allowed_hosts", c.server.allowed_hosts, AllowedHostRule);
    s.Strings("allowed_origins", c.server.allowed_origins, AllowedOriginRule);
    static const std::set<std::string> kLevels{"trace", "debug", "info", "warn", "error", "critical", "off"};
    if (!kLevels.count(c.server.log_level)) {
      s.Fail("/server/log_level", "must be one of trace, debug, info, warn, error, critical, off (got \"" + c.server.log_level + "\")");
    }
    s.Finish();
  }
  if (top.Has("websocket")) {
    ObjectReader w(top.Raw("websocket"), "/websocket", source);
    w.Integer("max_clients", c.websocket.max_clients, 1, 10000);
    w.Integer("max_message_bytes", c.websocket.max_message_bytes, 64, 16 << 20);
    w.Number("idle_timeout_s", c.websocket.idle_timeout_s, 0, 3600, true);
    w.Number("backlog_close_s", c.websocket.backlog_close_s, 0, 3600, true);
    w.Number("max_commands_per_s", c.websocket.max_commands_per_s, 0, 100000, true);
    w.Integer("max_command_burst", c.websocket.max_command_burst, 1, 100000);
    w.Finish();
  }
  if (top.Has("fleet")) {
    ObjectReader f(top.Raw("fleet"), "/fleet", source);
    FleetSettings& fl = c.fleet;
    f.Bool("enabled", fl.enabled);
    f.String("broker", fl.broker);
    if (fl.broker.rfind("mqtt://", 0) != 0 && fl.broker.rfind("mqtts://", 0) != 0) {
      f.Fail("/fleet/broker", "must be mqtt://HOST[:PORT] or mqtts://HOST[:PORT]" + Got(json(fl.broker)));
    }
    f.String("client_id", fl.client_id);
    f.OptionalString("username", fl.username);
    f.OptionalString("password_file", fl.password_file);
    f.String("ca_file", fl.ca_file);
    f.String("cert_file", fl.cert_file);
    f.String("key_file", fl.key_file);
    f.String("interface_name", fl.interface_name);
    f.String("manufacturer", fl.manufacturer);
    f.String("serial_number", fl.serial_number);
    f.String("map_id", fl.map_id);
    for (const auto& [key, value] : {std::pair<const char*, const std::string*>{"interface_name", &fl.interface_name},
                                     {"manufacturer", &fl.manufacturer},
                                     {"serial_number", &fl.serial_number}}) {
      if (const std::string broken = VdaTopicLevelRule(*value); !broken.empty()) f.Fail(std::string("/fleet/") + key, broken + Got(json(*value)));
    }
    if (fl.map_id.empty() || fl.map_id.size() > 128) f.Fail("/fleet/map_id", "must be 1 to 128 characters" + Got(json(fl.map_id)));
    if (fl.client_id.size() > 128) f.Fail("/fleet/client_id", "must be at most 128 characters");
    f.Number("state_interval_s", fl.state_interval_s, 0.1, 30.0);
    f.Number("visualization_hz", fl.visualization_hz, 0.0, 50.0);
    f.Integer("keepalive_s", fl.keepalive_s, 5, 600);  // libmosquitto refuses less than 5
    f.Integer("reconnect_min_s", fl.reconnect_min_s, 1, 600);
    f.Integer("reconnect_max_s", fl.reconnect_max_s, 1, 3600);
    if (fl.reconnect_max_s < fl.reconnect_min_s) f.Fail("/fleet/reconnect_max_s", "must be >= reconnect_min_s (" + std::to_string(fl.reconnect_min_s) + ")");
    f.Number("local_hold_s", fl.local_hold_s, 0.0, 3600.0);
    f.Number("deviation_xy_m", fl.deviation_xy_m, 0.0, 10.0, true);
    f.Number("deviation_theta_rad", fl.deviation_theta_rad, 0.0, 3.14159265, true);
    f.Number("height_m", fl.height_m, 0.0, 100.0);
    f.Number("wheel_width_m", fl.wheel_width_m, 0.0, 10.0);
    f.Finish();
  }
  top.Finish();
  Validate(c, source);
  return c;
}

namespace {

bool IsHostChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '.' || c == '_'; }

std::string PortRule(const std::string& port) {
  if (port.empty() || port.size() > 5 || !std::all_of(port.begin(), port.end(), [](unsigned char c) { return std::isdigit(c); })) {
    return "the port must be a number";
  }
  const int value = std::stoi(port);
  return value >= 1 && value <= 65535 ? "" : "the port must be between 1 and 65535";
}

}  // namespace

std::string AllowedHostRule(const std::string& host) {
  if (host.empty() || host.size() > 253) return "must be a host name of 1 to 253 characters";
  if (!std::all_of(host.begin(), host.end(), IsHostChar)) {
    return "must be a host name (letters, digits, '-', '.', '_'), without scheme, port or path";
  }
  return "";
}

std::string AllowedOriginRule(const std::string& origin) {
  const std::string kRule = "must be an origin as a browser sends it: http://HOST[:PORT] or https://HOST[:PORT], without a path";
  const std::size_t sep = origin.find("://");
  if (sep == std::string::npos) return kRule;
  const std::string scheme = origin.substr(0, sep);
  if (scheme != "http" && scheme != "https") return kRule;
  std::string rest = origin.substr(sep + 3);
  std::string host;
  std::string port;
  if (!rest.empty() && rest.front() == '[') {
    const std::size_t close = rest.find(']');
    if (close == std::string::npos) return kRule;
    host = rest.substr(1, close - 1);
    if (host.empty() || !std::all_of(host.begin(), host.end(), [](unsigned char c) { return std::isxdigit(c) || c == ':' || c == '.'; })) return kRule;
    rest = rest.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return kRule;
      port = rest.substr(1);
      if (const std::string broken = PortRule(port); !broken.empty()) return kRule;
    }
    return "";
  }
  const std::size_t colon = rest.find(':');
  host = rest.substr(0, colon);
  if (host.empty() || !std::all_of(host.begin(), host.end(), IsHostChar)) return kRule;
  if (colon != std::string::npos && !PortRule(rest.substr(colon + 1)).empty()) return kRule;
  return "";
}

RobotConfig LoadConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "/", "cannot open the file for reading");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    // parse_error, but also out_of_range for a number too large for a double (1e400).
    throw ConfigError(path, "/", std::string("invalid JSON: ") + e.what());
  }
  return ConfigFromJson(j, path);
}

namespace {

json DriveToJson(const RobotConfig& c, const json& sim) {
  json drive = {{"kind", c.drive.kind}, {"sim", sim}};
  // Shown when the backend is SocketCAN or the config set it.
  const SocketCanSettings& sc = c.drive.socketcan;
  if (c.drive.kind != "socketcan" && sc.wheels.empty()) return drive;
  json wheels = json::array();
  for (const CanWheelSettings& w : sc.wheels) {
    wheels.push_back({{"node_id", w.node_id},
                      {"gear_ratio", w.gear_ratio},
                      {"direction", w.direction},
                      {"velocity_units_per_turn_s", w.velocity_units_per_turn_s},
                      {"counts_per_turn", w.counts_per_turn}});
  }
  drive["socketcan"] = {{"interface", sc.interface},
                        {"bitrate", sc.bitrate},
                        {"can_rate_hz", sc.can_rate_hz},
                        {"protocol", sc.protocol == CanProtocol::kOdrive ? "odrive" : "cia402"},
                        {"odrive_firmware", sc.odrive_firmware == OdriveFirmware::k05 ? "0.5" : "0.6"},
                        {"odrive_vel_ramp", sc.odrive_vel_ramp},
                        {"odrive_request_encoder", sc.odrive_request_encoder},
                        {"heartbeat_period_s", sc.heartbeat_period_s},
                        {"heartbeat_lost_periods", sc.heartbeat_lost_periods},
                        {"stale_feedback_cycles", sc.stale_feedback_cycles},
                        {"drive_watchdog_s", sc.drive_watchdog_s},
                        {"controller_node_id", sc.controller_node_id},
                        {"controller_heartbeat_s", sc.controller_heartbeat_s},
                        {"startup_timeout_s", sc.startup_timeout_s},
                        {"reset_timeout_s", sc.reset_timeout_s},
                        {"max_tx_failure_cycles", sc.max_tx_failure_cycles},
                        {"standstill_rad_s", sc.standstill_rad_s},
                        {"wheels", wheels}};
  return drive;
}

}  // namespace

json ConfigToJson(const RobotConfig& c) {
  json wheels = json::array();
  for (std::size_t i = 0; i < c.wheels.size(); ++i) {
    const WheelSpec& w = c.wheels[i];
    wheels.push_back({{"name", w.name},
                      {"x_m", w.x_m},
                      {"y_m", w.y_m},
                      {"beta_deg", w.beta_rad * kDegPerRad},
                      {"gamma_deg", w.gamma_rad * kDegPerRad},
                      {"radius_m", w.radius_m},
                      {"max_wheel_speed_rad_s", w.max_wheel_speed_rad_s},
                      {"max_accel_rad_s2", c.wheel_limits[i].max_accel_rad_s2}});
  }
  json rt = {{"enabled", c.loop.realtime.enabled}, {"priority", c.loop.realtime.priority}, {"cpu", nullptr}};
  if (c.loop.realtime.cpu) rt["cpu"] = *c.loop.realtime.cpu;
  json sim = {{"time_constant_s", c.drive.sim.time_constant_s},
              {"max_accel_rad_s2", c.drive.sim.max_accel_rad_s2},
              {"encoder_counts_per_rev", c.drive.sim.encoder_counts_per_rev},
              {"noise_rad_s", c.drive.sim.noise_rad_s},
              {"seed", c.drive.sim.seed},
              {"enable_delay_s", c.drive.sim.enable_delay_s},
              {"activate_timeout_s", c.drive.sim.activate_timeout_s}};
  // Shown only when set: a rehearsal setting, absent from ordinary configs.
  if (!c.drive.sim.faults.empty()) {
    json faults = json::array();
    for (const SimScriptedFault& f : c.drive.sim.faults) {
      const std::string wheel = f.wheel.value < c.wheels.size() ? c.wheels[f.wheel.value].name : std::to_string(f.wheel.value);
      faults.push_back({{"wheel", wheel}, {"fault", ScriptedFaultName(f)}, {"at_s", f.at_s}, {"persistent", f.persistent}});
    }
    sim["faults"] = faults;
  }
  if (!c.drive.sim.inverted_wheels.empty()) {
    json inverted = json::array();
    for (const WheelIndex w : c.drive.sim.inverted_wheels) {
      inverted.push_back(w.value < c.wheels.size() ? c.wheels[w.value].name : std::to_string(w.value));
    }
    sim["inverted_wheels"] = inverted;
  }
  return {
      {"name", c.name},
      {"description", c.description},
      {"wheels", wheels},
      {"limits",
       {{"stop_decel_rad_s2", c.limits.stop_decel_rad_s2},
        {"estop_decel_rad_s2", c.limits.estop_decel_rad_s2},
        {"watchdog_s", c.limits.watchdog_s}}},
      {"loop", {{"rate_hz", c.loop.rate_hz}, {"realtime", rt}}},
      {"drive", DriveToJson(c, sim)},
      // The token is a secret: the effective config says only whether one is set.
      {"server",
       {{"bind", c.server.bind},
        {"port", c.server.port},
        {"ws_port", c.server.ws_port},
        {"token", c.server.token ? json("***") : json(nullptr)},
        {"allow_remote_without_token", c.server.allow_remote_without_token},
        {"protect_reads", c.server.protect_reads},
        {"web_root", c.server.web_root},
        {"log_level", c.server.log_level},
        {"allowed_hosts", c.server.allowed_hosts},
        {"allowed_origins", c.server.allowed_origins}}},
      {"websocket",
       {{"max_clients", c.websocket.max_clients},
        {"max_message_bytes", c.websocket.max_message_bytes},
        {"idle_timeout_s", c.websocket.idle_timeout_s},
        {"backlog_close_s", c.websocket.backlog_close_s},
        {"max_commands_per_s", c.websocket.max_commands_per_s},
        {"max_command_burst", c.websocket.max_command_burst}}},
      {"fleet",
       {{"enabled", c.fleet.enabled},
        {"broker", c.fleet.broker},
        {"client_id", c.fleet.client_id},
        {"username", c.fleet.username ? json(*c.fleet.username) : json(nullptr)},
        {"password_file", c.fleet.password_file ? json(*c.fleet.password_file) : json(nullptr)},
        {"ca_file", c.fleet.ca_file},
        {"cert_file", c.fleet.cert_file},
        {"key_file", c.fleet.key_file},
        {"interface_name", c.fleet.interface_name},
        {"manufacturer", c.fleet.manufacturer},
        {"serial_number", c.fleet.serial_number},
        {"map_id", c.fleet.map_id},
        {"state_interval_s", c.fleet.state_interval_s},
        {"visualization_hz", c.fleet.visualization_hz},
        {"keepalive_s", c.fleet.keepalive_s},
        {"reconnect_min_s", c.fleet.reconnect_min_s},
        {"reconnect_max_s", c.fleet.reconnect_max_s},
        {"local_hold_s", c.fleet.local_hold_s},
        {"deviation_xy_m", c.fleet.deviation_xy_m},
        {"deviation_theta_rad", c.fleet.deviation_theta_rad},
        {"height_m", c.fleet.height_m},
        {"wheel_width_m", c.fleet.wheel_width_m}}},
  };
}

namespace {

// First JSON path where a and b differ (a is the current, b the patched form), or "".
std::string FirstDifference(const json& a, const json& b, const std::string& path) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : b.items()) {
      if (!a.contains(k)) return path + "/" + k;
      std::string d = FirstDifference(a.at(k), v, path + "/" + k);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a.is_array() && b.is_array()) {
    if (a.size() != b.size()) return path;
    for (std::size_t i = 0; i < a.size(); ++i) {
      std::string d = FirstDifference(a[i], b[i], path + "/" + std::to_string(i));
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a.is_number() && b.is_number()) return a.get<double>() == b.get<double>() ? "" : path;
  return a == b ? "" : path;
}

}  // namespace

RobotConfig ApplyConfigPatch(const RobotConfig& current, const json& patch, std::string* changed_start_only) {
  const std::string source = "patch";
  if (!patch.is_object()) throw ConfigError(source, "/", "must be a JSON object" + Got(patch));
  json base = ConfigToJson(current);
  json merged = base;
  // The token is never echoed, so keep the real one unless the patch names it.
  merged["server"]["token"] = current.server.token ? json(*current.server.token) : json(nullptr);
  for (const auto& [k, v] : patch.items()) {
    if (k == "wheels") {
      if (!v.is_array()) throw ConfigError(source, "/wheels", "must be an array of wheel objects" + Got(v));
      if (v.size() != current.wheels.size()) {
        throw ConfigError(source, "/wheels",
                          "must list all " + std::to_string(current.wheels.size()) + " wheels, in config order (got " +
                              std::to_string(v.size()) + ")");
      }
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (!v[i].is_object()) throw ConfigError(source, "/wheels/" + std::to_string(i), "must be an object" + Got(v[i]));
        merged["wheels"][i].merge_patch(v[i]);
      }
    } else if (merged.contains(k) && merged[k].is_object() && v.is_object()) {
      merged[k].merge_patch(v);
    } else {
      merged[k] = v;
    }
  }
  RobotConfig next = ConfigFromJson(merged, source);
  if (changed_start_only) {
    changed_start_only->clear();
    json live_base = ConfigToJson(next);
    // Only the per-wheel limits and /limits apply live; compare everything else.
    json a = base, b = live_base;
    for (auto* j : {&a, &b}) {
      for (auto& w : (*j)["wheels"]) {
        w.erase("max_wheel_speed_rad_s");
        w.erase("max_accel_rad_s2");
      }
      j->erase("limits");
      j->erase("description");
      (*j)["server"].erase("token");
    }
    *changed_start_only = FirstDifference(a, b, "");
    if (changed_start_only->empty() && next.server.token != current.server.token) *changed_start_only = "/server/token";
  }
  return next;
}

std::string VdaTopicLevelRule(const std::string& value) {
  if (value.empty()) return "must not be empty";
  if (value.size() > 128) return "must be at most 128 characters";
  for (const char c : value) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.' || c == ':' || c == '-';
    if (!ok) return "may hold only A-Z a-z 0-9 _ . : - (VDA 5050 6.3; '/' and '$' would break the topic), got '" + std::string(1, c) + "'";
  }
  return "";
}

}  // namespace mecanumd
