#pragma once
// Shared by the libFuzzer targets: an invariant check that aborts (libFuzzer
// saves the input as a crash), the splitting of one input into a sequence of
// messages, and a real control loop in stepping mode with its edge services.

#include "core/config/config_json.hpp"
#include "core/drive/drive_factory.hpp"
#include "core/loop/control_loop.hpp"
#include "server/command_service.hpp"
#include "server/config_store.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace mecanumd::fuzz {

/// An invariant that must hold for every input; on failure prints why and aborts.
#define FUZZ_CHECK(cond, what)                                                                  \
  do {                                                                                          \
    if (!(cond)) {                                                                              \
      std::fprintf(stderr, "FUZZ_CHECK failed at %s:%d: %s\n  %s\n", __FILE__, __LINE__, #cond, \
                   std::string(what).c_str());                                                  \
      std::abort();                                                                             \
    }                                                                                           \
  } while (0)

/// Records of one input, separated by NUL bytes (a byte JSON text never
/// holds raw), so one input can be a sequence: e-stop, then a twist, ...
/// At most `max_records`, so an input of NULs cannot take long.
inline std::vector<std::string_view> SplitRecords(const std::uint8_t* data, std::size_t size, std::size_t max_records = 16) {
  std::vector<std::string_view> out;
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  while (out.size() < max_records) {
    const std::size_t end = all.find('\0', start);
    out.push_back(all.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return out;
}

/// The paper preset, read once from the source tree.
inline const RobotConfig& PaperConfig() {
  static const RobotConfig config = [] {
    RobotConfig c = LoadConfigFile(MECANUMD_SOURCE_DIR "/config/paper_mecanum.json");
    c.loop.realtime.enabled = false;  // stepping mode only; no thread is ever started
    return c;
  }();
  return config;
}

/// A control loop on the simulated drive, in stepping mode (no threads), with
/// the ConfigStore and CommandService the server builds around it.
///
/// Building a ControlLoop costs more than most inputs (it zeroes its latency
/// histogram and event ring), so one rig serves every input of a run and
/// Reset() brings it back through the API before each: e-stop cleared, stop,
/// the preset's live limits, odometry at the origin. What may remain is wheel
/// motion still ramping down and the loop's clock; a crash file replayed on
/// its own (a fresh process) starts from a fresh rig.
struct Rig {
  explicit Rig(const RobotConfig& config = PaperConfig())
      : loop(config, MakeDrive(config)),
        store(config),
        commands(loop, store),
        initial_live(store.live_limits()),
        initial_limits(ConfigJsonLiveLimits(store.ConfigJson())) {
    loop.Start();
  }
  ~Rig() { (void)loop.Shutdown(); }
  Rig(const Rig&) = delete;
  Rig& operator=(const Rig&) = delete;

  /// The rig shared by every input of this process, reset.
  static Rig& Shared() {
    static Rig* rig = new Rig();  // never destroyed: no exit-time order issues
    rig->Reset();
    return *rig;
  }

  void Reset() {
    (void)commands.EStopClear(0);
    (void)commands.Stop(0);
    (void)commands.OdometryReset(nullptr, 0);
    const LiveLimits now = store.live_limits();
    if (now.max_wheel_speed_rad_s != initial_live.max_wheel_speed_rad_s || now.max_accel_rad_s2 != initial_live.max_accel_rad_s2 ||
        !(now.motion == initial_live.motion)) {
      auto restored = store.Patch(initial_limits, loop);
      FUZZ_CHECK(std::holds_alternative<nlohmann::json>(restored), "restoring the preset's limits was refused");
    }
    Step();
  }

  /// The live part of a config JSON ({"limits","wheels":[{speed, accel}]}), a patch that restores it.
  static nlohmann::json ConfigJsonLiveLimits(const nlohmann::json& config) {
    nlohmann::json wheels = nlohmann::json::array();
    for (const auto& w : config.at("wheels")) {
      wheels.push_back({{"max_wheel_speed_rad_s", w.at("max_wheel_speed_rad_s")}, {"max_accel_rad_s2", w.at("max_accel_rad_s2")}});
    }
    return {{"limits", config.at("limits")}, {"wheels", wheels}};
  }

  /// One cycle at the nominal period, then the telemetry invariants.
  void Step() {
    loop.Step(1.0 / loop.rate_hz());
    while (loop.TryPopEvent()) {
    }
    CheckTelemetry();
  }

  /// What must hold after every cycle whatever was sent: finite state, the
  /// scale in [0, 1], every wheel's command and limit within the envelope.
  void CheckTelemetry() const {
    const Telemetry t = loop.ReadTelemetry();
    const LiveLimits& envelope = store.envelope();
    FUZZ_CHECK(t.wheel_count == envelope.wheel_count, "wheel count");
    FUZZ_CHECK(std::isfinite(t.saturation_scale) && t.saturation_scale >= 0.0 && t.saturation_scale <= 1.0,
               "scale " + std::to_string(t.saturation_scale));
    FUZZ_CHECK(std::isfinite(t.twist.vx_m_s) && std::isfinite(t.twist.vy_m_s) && std::isfinite(t.twist.wz_rad_s), "applied twist finite");
    FUZZ_CHECK(std::isfinite(t.pose.x_m) && std::isfinite(t.pose.y_m) && std::isfinite(t.pose.theta_rad), "pose finite");
    for (std::size_t i = 0; i < t.wheel_count; ++i) {
      const WheelTelemetry& w = t.wheels[i];
      const double limit = envelope.max_wheel_speed_rad_s[i];
      FUZZ_CHECK(std::isfinite(w.command_rad_s) && std::abs(w.command_rad_s) <= limit * (1.0 + 1e-9),
                 "wheel " + std::to_string(i) + " command " + std::to_string(w.command_rad_s) + " beyond " + std::to_string(limit));
      FUZZ_CHECK(w.limit_rad_s > 0.0 && w.limit_rad_s <= limit, "wheel " + std::to_string(i) + " limit " + std::to_string(w.limit_rad_s));
    }
  }

  ControlLoop loop;
  server::ConfigStore store;
  server::CommandService commands;
  const LiveLimits initial_live;
  const nlohmann::json initial_limits;  ///< the patch that restores initial_live
};

/// An error reply as the API promises it: a 4xx/5xx status, a code and a message.
inline void CheckError(const server::ApiError& e, std::string_view where) {
  FUZZ_CHECK(e.status >= 400 && e.status <= 599, std::string(where) + ": status " + std::to_string(e.status));
  FUZZ_CHECK(!e.code.empty() && !e.message.empty(), std::string(where) + ": empty code or message");
  // An unknown field is named as sent, and "" is a valid JSON key.
  if (e.field && e.code != "unknown_field") FUZZ_CHECK(!e.field->empty(), std::string(where) + ": empty field name (" + e.code + ")");
}

}  // namespace mecanumd::fuzz
