#pragma once
// Geometry of one wheel and of a whole layout (Modern Robotics ch. 13 notation).

#include <stdexcept>
#include <string>
#include <vector>

namespace mecanumd {

/// One omni or Mecanum wheel, as the paper's Table 1 describes it.
struct WheelSpec {
  std::string name;
  double x_m{0.0};        ///< position in B (Fwd +)
  double y_m{0.0};        ///< position in B (Left +)
  double beta_rad{0.0};   ///< driving direction, from body x (CCW +)
  double gamma_rad{0.0};  ///< roller (free-sliding) angle relative to the driving direction
  double radius_m{0.0};
  double max_wheel_speed_rad_s{0.0};  ///< speed limit, a magnitude (> 0)
  bool operator==(const WheelSpec&) const = default;
};

/// Checks every wheel (finite numbers, |gamma| < 90 deg, radius > 0, limit > 0,
/// unique non-empty names, 3 <= m <= kMaxWheels) and that H(0) has rank 3.
/// Throws std::invalid_argument whose message names the wheel (its index and
/// name) and the rule, e.g. "wheels[2] (rear_right): gamma_deg must be ...".
/// The JSON path is added by the config loader.
void ValidateLayout(const std::vector<WheelSpec>& wheels);

/// Error thrown by ValidateLayout; carries the offending wheel index (or -1
/// for layout-wide rules) and the field, so the config loader can build a
/// JSON path.
struct LayoutError : std::invalid_argument {
  LayoutError(int wheel_index_in, std::string field_in, const std::string& message)
      : std::invalid_argument(message), wheel_index(wheel_index_in), field(std::move(field_in)) {}
  int wheel_index{-1};
  std::string field;
};

}  // namespace mecanumd
