#pragma once
// VDA 5050 2.1.0 over MQTT (docs/fleet.md): the vehicle side of a master
// control. One "fleet" thread drains the MQTT inbox, runs the order state
// machine (core/fleet) against the loop's telemetry, drives the order
// through MotionService (the same planned-motion path as POST
// /api/v1/cmd/path: the released base as one path, the last released node
// as the stop) and publishes state, visualization and factsheet.
// libmosquitto's thread does the network I/O. Neither ever touches the loop
// other than by the command path (CommandService, MotionService) and
// ControlLoop::ReadTelemetry.

#include "core/config/robot_config.hpp"
#include "core/fleet/order_machine.hpp"
#include "core/fleet/vda_json.hpp"
#include "core/loop/command.hpp"
#include "core/loop/telemetry.hpp"
#include "server/fleet/mqtt_client.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace mecanumd {
class ControlLoop;
}

namespace mecanumd::server {

class CommandService;
class ConfigStore;

/// Commands from master control carry this source (never a WebSocket id or REST's 0).
inline constexpr SourceId kFleetSource = 0xF1EE7000'00000000ULL;

class FleetService {
 public:
  FleetService(const RobotConfig& config, ControlLoop& loop, CommandService& commands, ConfigStore& store, std::optional<std::string> password);
  ~FleetService();
  FleetService(const FleetService&) = delete;
  FleetService& operator=(const FleetService&) = delete;

  /// Starts the MQTT client and the fleet thread; returns at once (the broker may be down).
  void Start();
  /// Publishes OFFLINE (retained), disconnects cleanly, joins the thread. The order stops with the loop.
  void Stop();

  /// GET /api/v1/fleet: connection, topics, operating mode, the last state message.
  [[nodiscard]] nlohmann::json Status() const;

 private:
  using Clock = std::chrono::steady_clock;

  void Run();
  void Tick();
  void HandleOrder(const std::string& payload, const Telemetry& t);
  void HandleInstantActions(const std::string& payload, const Telemetry& t);
  void RunInstantAction(const fleet::Action& action, const Telemetry& t);
  void MonitorPlan(const Telemetry& t);
  void DriveIfNeeded(const Telemetry& t);
  void StopMotion();
  void Interrupt(const std::string& type, const std::string& level, const std::string& text);
  // Who is in charge: a local operator's action starts local_hold_s of MANUAL.
  void NoteLocalOperator(Clock::time_point now);
  void UpdateOperatingMode(Clock::time_point now);
  [[nodiscard]] std::string CannotStart(const Telemetry& t) const;
  [[nodiscard]] nlohmann::json PathBody(const std::vector<fleet::Node>& nodes) const;
  [[nodiscard]] std::optional<std::string> PlanProblem(const std::vector<fleet::Node>& nodes);
  void PublishState(const Telemetry& t, bool force);
  void PublishVisualization(const Telemetry& t);
  void PublishFactsheet();
  void PublishConnection(const char* state);
  [[nodiscard]] fleet::HeaderFields Header(std::atomic<std::uint32_t>& counter) const;
  [[nodiscard]] std::string Topic(const char* name) const;
  void AddMessageError(fleet::VdaError error);

  RobotConfig config_;
  ControlLoop& loop_;
  CommandService& commands_;
  ConfigStore& store_;
  std::string prefix_;  // {interfaceName}/v2/{manufacturer}/{serialNumber}/
  fleet::VehicleIdentity identity_;
  std::unique_ptr<MqttClient> mqtt_;

  std::atomic<std::uint32_t> state_id_{0}, visualization_id_{0}, connection_id_{0}, factsheet_id_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> force_state_{false};  // a (re)connect: publish a state at once
  std::thread thread_;

  // Fleet-thread state.
  fleet::OrderMachine order_;
  std::uint64_t plan_id_{0};          // the plan driving the current base (0: none)
  std::uint32_t plan_last_seq_{0};    // sequenceId of its last node
  bool plan_done_{true};
  bool expected_stop_{false};         // the fleet itself stopped the plan (pause, cancel)
  bool paused_{false};
  std::vector<std::string> waiting_for_rest_;  // cancelOrder / startPause actions: FINISHED once the vehicle stands
  Clock::time_point last_local_{};
  bool local_seen_{false};
  Pose2d last_pose_{};
  bool have_pose_{false};
  std::uint64_t dropped_seen_{0};
  std::vector<fleet::VdaError> live_errors_;
  std::string last_signature_;
  Clock::time_point last_state_{}, last_visualization_{};
  double speed_max_m_s_{0.0};

  mutable std::mutex status_mutex_;
  nlohmann::json last_state_json_;
  fleet::OperatingMode operating_mode_{fleet::OperatingMode::kAutomatic};
};

}  // namespace mecanumd::server
