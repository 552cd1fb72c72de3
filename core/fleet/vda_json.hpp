#pragma once
// The messages this vehicle publishes (state, visualization, connection,
// factsheet) as JSON, from plain inputs. Pure: the caller supplies the
// header id and the time.

#include "core/config/robot_config.hpp"
#include "core/fleet/order_machine.hpp"
#include "core/kinematics/kinematics.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace mecanumd::fleet {

struct HeaderFields {
  std::uint32_t header_id{0};
  std::string timestamp;
  std::string manufacturer;
  std::string serial_number;
};

/// Who commands the vehicle (state.operatingMode, 6.10.6).
enum class OperatingMode : std::uint8_t { kAutomatic, kSemiautomatic, kManual, kService };
[[nodiscard]] const char* OperatingModeName(OperatingMode m);

struct StateInputs {
  HeaderFields header;
  const OrderMachine* order{nullptr};
  Pose2d pose;
  BodyTwist velocity;  ///< measured, body frame
  std::string map_id;
  bool position_initialized{true};
  bool driving{false};
  bool paused{false};
  OperatingMode operating_mode{OperatingMode::kAutomatic};
  std::string estop{"NONE"};  ///< safetyState.eStop: AUTOACK, MANUAL, REMOTE, NONE
  std::vector<VdaError> errors;  ///< besides the order's own warnings
  std::vector<std::pair<std::string, std::string>> information;  ///< (infoType, infoDescription), level INFO
};

[[nodiscard]] nlohmann::json StateJson(const StateInputs& in);
[[nodiscard]] nlohmann::json VisualizationJson(const HeaderFields& header, const Pose2d& pose, const BodyTwist& velocity,
                                               const std::string& map_id, bool position_initialized);
/// connectionState: "ONLINE", "OFFLINE" or "CONNECTIONBROKEN".
[[nodiscard]] nlohmann::json ConnectionJson(const HeaderFields& header, const std::string& connection_state);

/// What the factsheet describes besides the wheels.
struct FactsheetInputs {
  HeaderFields header;
  std::string series_name;
  std::string series_description;
  double height_m{0.0};
  double wheel_width_m{0.0};
  double max_load_kg{0.0};
  double state_interval_s{30.0};
  double visualization_interval_s{1.0};
};

/// The factsheet from the real geometry: wheels from the kinematics, speeds
/// from the feasible region (wheel speed limits), accelerations from the
/// wheel acceleration limits and the stop deceleration.
[[nodiscard]] nlohmann::json FactsheetJson(const FactsheetInputs& in, const ChassisKinematics& kinematics, const std::vector<WheelLimits>& wheel_limits,
                                           const MotionLimits& motion_limits);

/// The instant actions this vehicle performs (factsheet agvActions and the executor).
inline constexpr const char* kSupportedInstantActions[] = {"cancelOrder", "startPause", "stopPause", "stateRequest", "factsheetRequest", "initPosition"};

}  // namespace mecanumd::fleet
