#include "core/kinematics/wheel_geometry.hpp"

#include "core/kinematics/kinematics.hpp"
#include "core/kinematics/types.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

namespace mecanumd {
namespace {

constexpr double kMaxGammaDeg = 89.0;

std::string Where(std::size_t i, const WheelSpec& w) {
  std::ostringstream os;
  os << "wheels[" << i << "]";
  if (!w.name.empty()) os << " (" << w.name << ")";
  return os.str();
}

void RequireFinite(std::size_t i, const WheelSpec& w, const char* field, double v) {
  if (!std::isfinite(v)) {
    throw LayoutError(static_cast<int>(i), field, Where(i, w) + ": " + field + ": must be a finite number");
  }
}

}  // namespace

void ValidateLayout(const std::vector<WheelSpec>& wheels) {
  if (wheels.size() < kMinWheels || wheels.size() > kMaxWheels) {
    std::ostringstream os;
    os << "wheels: must list between " << kMinWheels << " and " << kMaxWheels << " wheels (got " << wheels.size() << ")";
    throw LayoutError(-1, "wheels", os.str());
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    const WheelSpec& w = wheels[i];
    if (w.name.empty()) throw LayoutError(static_cast<int>(i), "name", Where(i, w) + ": name: must not be empty");
    if (!names.insert(w.name).second) {
      throw LayoutError(static_cast<int>(i), "name", Where(i, w) + ": name: must be unique (\"" + w.name + "\" is used twice)");
    }
    RequireFinite(i, w, "x_m", w.x_m);
    RequireFinite(i, w, "y_m", w.y_m);
    RequireFinite(i, w, "beta_deg", w.beta_rad);
    RequireFinite(i, w, "gamma_deg", w.gamma_rad);
    RequireFinite(i, w, "radius_m", w.radius_m);
    RequireFinite(i, w, "max_wheel_speed_rad_s", w.max_wheel_speed_rad_s);
    const double gamma_deg = w.gamma_rad * 180.0 / std::numbers::pi;
    if (std::abs(gamma_deg) > kMaxGammaDeg + 1e-9) {
      std::ostringstream os;
      os << Where(i, w) << ": gamma_deg: must be between -89 and 89 (got " << gamma_deg << ")";
      throw LayoutError(static_cast<int>(i), "gamma_deg", os.str());
    }
    if (!(w.radius_m > 0.0)) {
      std::ostringstream os;
      os << Where(i, w) << ": radius_m: must be > 0 (got " << w.radius_m << ")";
      throw LayoutError(static_cast<int>(i), "radius_m", os.str());
    }
    if (!(w.max_wheel_speed_rad_s > 0.0)) {
      std::ostringstream os;
      os << Where(i, w) << ": max_wheel_speed_rad_s: must be > 0 (got " << w.max_wheel_speed_rad_s << ")";
      throw LayoutError(static_cast<int>(i), "max_wheel_speed_rad_s", os.str());
    }
  }

  HMatrix H(static_cast<Eigen::Index>(wheels.size()), 3);
  for (std::size_t i = 0; i < wheels.size(); ++i) H.row(static_cast<Eigen::Index>(i)) = WheelRow(wheels[i]);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(H), Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  const double tol = 1e-9 * std::max(1.0, sv[0]);
  int rank = 0;
  for (Eigen::Index k = 0; k < sv.size(); ++k) rank += sv[k] > tol ? 1 : 0;
  if (rank < 3) {
    // The right singular vector of the smallest singular value is a twist no
    // wheel sees: the chassis can move along it freely and cannot be driven along it.
    const Eigen::Vector3d n = svd.matrixV().col(2);
    std::ostringstream os;
    os.precision(3);
    os << "wheels: H(0) has rank " << rank << ", needs 3: the twist (wz, vx, vy) = (" << n[0] << ", " << n[1] << ", "
       << n[2] << ") turns no wheel, so the chassis slides freely along it and cannot be driven there";
    if (std::abs(n[0]) < 1e-9) os << " (the free-sliding directions of all wheels are aligned)";
    throw LayoutError(-1, "wheels", os.str());
  }
}

}  // namespace mecanumd
