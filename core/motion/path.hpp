#pragma once
// Geometric paths for planned motion: q(s) = (phi, x, y) in the world frame W,
// as a function of a path parameter s. Pure maths: no I/O, no threads.
//
// Straight segments join the waypoints; each inner corner is replaced by a
// circular arc tangent to both segments whose distance from the corner is at
// most `corner_tolerance_m`, so the tangent is continuous and the robot does
// not have to stop there. s is the arc length in x-y (metres), except on a
// turn in place, where it is the heading change (radians): either way
// |q'(s)| > 0 everywhere, which the speed planner needs.

#include "core/kinematics/types.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace mecanumd::motion {

/// How the heading phi(s) evolves along the path.
enum class HeadingMode : std::uint8_t {
  kPath,       ///< face along the direction of travel (turning in from the start heading over the first segment)
  kFixed,      ///< keep the start heading
  kWaypoints,  ///< interpolate (C1) between the waypoints' theta_rad (a missing one keeps the previous)
};

struct Waypoint {
  double x_m{0.0};
  double y_m{0.0};
  std::optional<double> theta_rad;  ///< heading to reach here (kWaypoints only)
};

inline constexpr std::size_t kMaxWaypoints = 1000;
/// Consecutive points closer than this are refused (a repeated waypoint has no direction).
inline constexpr double kMinWaypointSpacing_m = 1e-3;
/// Below these the path has "zero length and no rotation".
inline constexpr double kMinPathLength_m = 1e-4;
inline constexpr double kMinRotation_rad = 1e-4;
inline constexpr double kMaxCornerTolerance_m = 10.0;

struct PathRequest {
  std::vector<Waypoint> waypoints;  ///< passed through in order, starting from the robot's pose
  HeadingMode heading{HeadingMode::kWaypoints};
  double corner_tolerance_m{0.05};  ///< max distance of the blended path from an inner waypoint (0: sharp corners, stop there)
};

/// A request the planner cannot follow. `field` is a JSON-pointer-like path
/// ("waypoints/3/x_m"), empty when the request as a whole is at fault.
class MotionError : public std::runtime_error {
 public:
  MotionError(std::string code, std::string field, const std::string& message)
      : std::runtime_error(message), code_(std::move(code)), field_(std::move(field)) {}
  [[nodiscard]] const std::string& code() const { return code_; }
  [[nodiscard]] const std::string& field() const { return field_; }

 private:
  std::string code_;
  std::string field_;
};

/// q, dq/ds and d2q/ds2 at one s, components ordered (phi, x, y) like WorldTwist.
struct PathPoint {
  Eigen::Vector3d q{Eigen::Vector3d::Zero()};
  Eigen::Vector3d dq{Eigen::Vector3d::Zero()};
  Eigen::Vector3d ddq{Eigen::Vector3d::Zero()};
};

class Path {
 public:
  /// Builds the path from `start_WB` through the waypoints. Throws MotionError.
  static Path Build(const Pose2d& start_WB, const PathRequest& request);

  [[nodiscard]] double length() const { return length_; }
  /// q and its derivatives at s (clamped to [0, length]). At a junction of two
  /// pieces, `from_left` takes the piece that ends there (the right one otherwise).
  [[nodiscard]] PathPoint Eval(double s, bool from_left = false) const;
  /// Every s where a piece or a heading segment starts or ends (sorted, with 0 and length).
  [[nodiscard]] const std::vector<double>& breakpoints() const { return breakpoints_; }
  /// s where q' jumps (sharp corner, start/end of a turn in place): the speed must be zero there.
  [[nodiscard]] const std::vector<double>& stop_points() const { return stop_points_; }
  /// s of each waypoint on the path (the arc's midpoint for a blended corner).
  [[nodiscard]] const std::vector<double>& waypoint_s() const { return waypoint_s_; }

 private:
  enum class PieceKind : std::uint8_t { kLine, kArc, kTurnInPlace };
  struct Piece {
    PieceKind kind{PieceKind::kLine};
    double s0{0.0};
    double length{0.0};
    Eigen::Vector2d p0{Eigen::Vector2d::Zero()};
    double direction_rad{0.0};  // travel direction at s0 (line, arc)
    double curvature{0.0};      // signed 1/R (arc)
  };
  // Cubic Hermite phi(s) on [s0, s1] with end values and end slopes.
  struct HeadingSegment {
    double s0{0.0}, s1{0.0};
    double phi0{0.0}, phi1{0.0};
    double slope0{0.0}, slope1{0.0};
  };

  [[nodiscard]] std::size_t FindPiece(double s, bool from_left) const;
  [[nodiscard]] std::size_t FindHeading(double s, bool from_left) const;

  std::vector<Piece> pieces_;
  std::vector<HeadingSegment> heading_;
  std::vector<double> breakpoints_;
  std::vector<double> stop_points_;
  std::vector<double> waypoint_s_;
  double length_{0.0};
};

}  // namespace mecanumd::motion
