#include "cli/commands.hpp"

#include "core/kinematics/feasible_region.hpp"
#include "core/kinematics/saturation.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <numbers>

namespace mecanumd::cli {
namespace {

using nlohmann::json;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
// A wheel counts as "at its limit" within this relative tolerance (rounding only).
constexpr double kAtLimitRelTol = 1e-9;

// -0.0 prints as "-0": show it as 0.
double Num(double x) { return x == 0.0 ? 0.0 : x; }

json TwistJson(double wz_rad_s, double vx_m_s, double vy_m_s) {
  return {{"wz_rad_s", Num(wz_rad_s)}, {"vx_m_s", Num(vx_m_s)}, {"vy_m_s", Num(vy_m_s)}};
}
json ToJson(const BodyTwist& t) { return TwistJson(t.wz_rad_s, t.vx_m_s, t.vy_m_s); }
json ToJson(const WorldTwist& t) { return TwistJson(t.wz_rad_s, t.vx_m_s, t.vy_m_s); }

json Header(const Robot& robot, const Options& o) {
  return {{"command", SubcommandName(o.subcommand)},
          {"config", robot.config_path},
          {"robot", robot.config.name},
          {"wheel_count", robot.kinematics.wheel_count()}};
}

json WheelsAtLimit(const ChassisKinematics& kin, const WheelVector& u) {
  json names = json::array();
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double limit = kin.max_wheel_speed_rad_s()[i];
    if (std::abs(u[i]) >= limit * (1.0 - kAtLimitRelTol)) names.push_back(kin.wheels()[static_cast<std::size_t>(i)].name);
  }
  return names;
}

json Inverse(const Robot& robot, const Options& o) {
  const ChassisKinematics& kin = robot.kinematics;
  json out = Header(robot, o);
  BodyTwist request_B{o.wz_rad_s, o.vx_m_s, o.vy_m_s};
  WheelVector raw;
  out["frame"] = o.frame == Frame::kWorld ? "world" : "body";
  if (o.frame == Frame::kWorld) {
    const WorldTwist request_W{o.wz_rad_s, o.vx_m_s, o.vy_m_s};
    request_B = WorldToBody(request_W, *o.theta_rad);
    raw = kin.InverseWorld(request_W, *o.theta_rad);  // u = H(theta) q_dot, paper eq. 13
    out["theta_rad"] = Num(*o.theta_rad);
    out["request"] = {{"twist_W", ToJson(request_W)}, {"twist_B", ToJson(request_B)}};
  } else {
    raw = kin.Inverse(request_B);  // u = H(0) V_b, paper eq. 14
    out["request"] = {{"twist_B", ToJson(request_B)}};
  }
  const SaturatedTwist sat = SaturateTwist(kin, request_B);
  json wheels = json::array();
  for (std::size_t i = 0; i < kin.wheel_count(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    wheels.push_back({{"name", kin.wheels()[i].name},
                      {"raw_rad_s", Num(raw[row])},
                      {"saturated_rad_s", Num(sat.wheels.wheel_speed_rad_s[row])},
                      {"limit_rad_s", kin.max_wheel_speed_rad_s()[row]}});
  }
  out["wheels"] = wheels;
  out["scale"] = sat.wheels.scale;
  out["limiting_wheel"] = sat.wheels.limiting_wheel ? json(kin.wheel_name(*sat.wheels.limiting_wheel)) : json(nullptr);
  out["saturated"] = {{"twist_B", ToJson(sat.twist)}};
  if (o.frame == Frame::kWorld) out["saturated"]["twist_W"] = ToJson(BodyToWorld(sat.twist, *o.theta_rad));
  return out;
}

json Forward(const Robot& robot, const Options& o) {
  const ChassisKinematics& kin = robot.kinematics;
  if (o.wheel_speed_rad_s.size() != kin.wheel_count()) {
    std::string names;
    for (const WheelSpec& w : kin.wheels()) names += (names.empty() ? "" : ", ") + w.name;
    throw UsageError("--wheels: expected " + std::to_string(kin.wheel_count()) + " values (" + names + "), got " +
                     std::to_string(o.wheel_speed_rad_s.size()));
  }
  WheelVector u(static_cast<Eigen::Index>(kin.wheel_count()));
  for (std::size_t i = 0; i < o.wheel_speed_rad_s.size(); ++i) u[static_cast<Eigen::Index>(i)] = o.wheel_speed_rad_s[i];
  const ForwardResult fk = kin.Forward(u);
  json out = Header(robot, o);
  json wheels = json::array();
  for (std::size_t i = 0; i < kin.wheel_count(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    wheels.push_back({{"name", kin.wheels()[i].name}, {"speed_rad_s", Num(u[row])}, {"residual_rad_s", Num(fk.residual[row])}});
  }
  out["wheels"] = wheels;
  out["twist_B"] = ToJson(fk.twist);
  const double residual_norm = fk.residual.norm();
  out["residual_norm_rad_s"] = residual_norm;
  // Consistent: the residual is rounding noise relative to the speeds given.
  out["consistent"] = residual_norm <= 1e-9 * std::max(1.0, u.norm());
  return out;
}

json MaxTwist(const Robot& robot, const Options& o) {
  const ChassisKinematics& kin = robot.kinematics;
  const BodyTwist direction{o.wz_rad_s, o.vx_m_s, o.vy_m_s};
  if (direction == BodyTwist{}) throw UsageError("max-twist: the direction (--vx, --vy, --wz) must not be zero");
  const MaxTwistResult r = MaxTwistAlong(kin, direction);
  const WheelVector u = kin.Inverse(r.twist);
  json out = Header(robot, o);
  out["direction_B"] = ToJson(direction);
  out["scale"] = r.scale;
  out["twist_B"] = ToJson(r.twist);
  json limiting = json::array();
  for (WheelIndex w : r.limiting_wheels) limiting.push_back(kin.wheel_name(w));
  out["limiting_wheels"] = limiting;
  json wheels = json::array();
  for (std::size_t i = 0; i < kin.wheel_count(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    wheels.push_back({{"name", kin.wheels()[i].name}, {"speed_rad_s", Num(u[row])}, {"limit_rad_s", kin.max_wheel_speed_rad_s()[row]}});
  }
  out["wheels"] = wheels;
  return out;
}

json Region(const Robot& robot, const Options& o) {
  const ChassisKinematics& kin = robot.kinematics;
  json out = Header(robot, o);
  out["wz_rad_s"] = Num(o.wz_rad_s);
  // The largest |wz| with vx = vy = 0: beyond it the polygon is empty.
  double max_wz = INFINITY;
  json over = json::array();
  for (Eigen::Index i = 0; i < kin.H().rows(); ++i) {
    const double h0 = std::abs(kin.H()(i, 0));
    const double limit = kin.max_wheel_speed_rad_s()[i];
    if (h0 > 0.0) max_wz = std::min(max_wz, limit / h0);
    if (h0 * std::abs(o.wz_rad_s) > limit) over.push_back(kin.wheels()[static_cast<std::size_t>(i)].name);
  }
  out["max_abs_wz_rad_s"] = std::isfinite(max_wz) ? json(max_wz) : json(nullptr);
  json vertices = json::array();
  for (const PlanarVelocity& v : FeasibleRegion(kin, o.wz_rad_s)) {
    vertices.push_back({{"vx_m_s", Num(v.vx_m_s)},
                        {"vy_m_s", Num(v.vy_m_s)},
                        {"limiting_wheels", WheelsAtLimit(kin, kin.Inverse({o.wz_rad_s, v.vx_m_s, v.vy_m_s}))}});
  }
  out["empty"] = vertices.empty();
  out["vertices"] = vertices;
  out["wheels_over_limit"] = over;
  return out;
}

json Info(const Robot& robot, const Options& o) {
  const ChassisKinematics& kin = robot.kinematics;
  json out = Header(robot, o);
  out["description"] = robot.config.description;
  json wheels = json::array();
  for (const WheelSpec& w : kin.wheels()) {
    wheels.push_back({{"name", w.name},
                      {"x_m", w.x_m},
                      {"y_m", w.y_m},
                      {"beta_deg", Num(w.beta_rad * kDegPerRad)},
                      {"gamma_deg", Num(w.gamma_rad * kDegPerRad)},
                      {"radius_m", w.radius_m},
                      {"max_wheel_speed_rad_s", w.max_wheel_speed_rad_s}});
  }
  out["wheels"] = wheels;
  out["twist_order"] = {"wz_rad_s", "vx_m_s", "vy_m_s"};
  json H = json::array();
  for (Eigen::Index i = 0; i < kin.H().rows(); ++i) H.push_back({Num(kin.H()(i, 0)), Num(kin.H()(i, 1)), Num(kin.H()(i, 2))});
  out["H"] = H;
  json F = json::array();
  for (Eigen::Index r = 0; r < 3; ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < kin.F().cols(); ++c) row.push_back(Num(kin.F()(r, c)));
    F.push_back(row);
  }
  out["F"] = F;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd{Eigen::MatrixXd(kin.H())};
  json sv = json::array();
  for (Eigen::Index k = 0; k < svd.singularValues().size(); ++k) sv.push_back(svd.singularValues()[k]);
  // Same tolerance as ValidateLayout; a loaded config always has rank 3.
  int rank = 0;
  for (Eigen::Index k = 0; k < svd.singularValues().size(); ++k) {
    rank += svd.singularValues()[k] > 1e-9 * std::max(1.0, svd.singularValues()[0]) ? 1 : 0;
  }
  out["rank"] = rank;
  out["singular_values"] = sv;
  return out;
}

}  // namespace

nlohmann::json RunCommand(const Robot& robot, const Options& o) {
  switch (o.subcommand) {
    case Subcommand::kInverse: return Inverse(robot, o);
    case Subcommand::kForward: return Forward(robot, o);
    case Subcommand::kMaxTwist: return MaxTwist(robot, o);
    case Subcommand::kRegion: return Region(robot, o);
    case Subcommand::kInfo: return Info(robot, o);
  }
  throw UsageError("unknown command");
}

}  // namespace mecanumd::cli
