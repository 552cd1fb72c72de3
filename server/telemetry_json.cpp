#include "server/telemetry_json.hpp"

namespace mecanumd::server {

using nlohmann::json;

json TwistToJson(const BodyTwist& t) { return {{"vx", t.vx_m_s}, {"vy", t.vy_m_s}, {"wz", t.wz_rad_s}}; }

namespace {
json NullableString(std::string_view s) { return s.empty() ? json(nullptr) : json(std::string(s)); }
json Latency(const LatencySummary& l) { return {{"p50", l.p50_us}, {"p99", l.p99_us}, {"max", l.max_us}}; }
}  // namespace

json PlanToJson(const Telemetry& t) {
  const PlanTelemetry& p = t.plan;
  if (p.id == 0) return nullptr;
  const std::string_view reason = ReasonName(p.end_reason);
  return {{"id", p.id},
          {"kind", PlanKindName(p.kind)},
          {"state", PlanStateName(p.state)},
          {"end_reason", reason.empty() ? json(nullptr) : json(std::string(reason))},
          {"elapsed_s", p.elapsed_s},
          {"duration_s", p.duration_s},
          {"remaining_s", p.remaining_s},
          {"progress", p.progress},
          {"reference", {{"x", p.reference.x_m}, {"y", p.reference.y_m}, {"theta", p.reference.theta_rad}}},
          {"tracking_error",
           {{"xy_m", p.error_xy_m}, {"theta_rad", p.error_theta_rad}, {"max_xy_m", p.max_error_xy_m}, {"max_theta_rad", p.max_error_theta_rad}}},
          {"peak_ratios",
           {{"command_speed", p.peak_command_speed_ratio},
            {"command_accel", p.peak_command_accel_ratio},
            {"measured_speed", p.peak_measured_speed_ratio}}}};
}

json TelemetryToJson(const Telemetry& t, const ChassisKinematics& kin, std::string_view backend_kind) {
  json wheels = json::array();
  for (std::size_t i = 0; i < t.wheel_count && i < kin.wheel_count(); ++i) {
    const WheelTelemetry& w = t.wheels[i];
    wheels.push_back({{"name", kin.wheels()[i].name},
                      {"command_rad_s", w.command_rad_s},
                      {"measured_rad_s", w.measured_rad_s},
                      {"position_rad", w.position_rad},
                      {"limit_rad_s", w.limit_rad_s},
                      {"fault", NullableString(DriveFaultName(w.fault))},
                      {"fault_detail", w.fault_detail != nullptr ? json(w.fault_detail) : json(nullptr)}});
  }
  const char* kind = t.command_kind == ActiveCommand::kTwist    ? "twist"
                     : t.command_kind == ActiveCommand::kWheels ? "wheels"
                     : t.command_kind == ActiveCommand::kPlan   ? "plan"
                                                                : "none";
  json histogram = json::array();
  for (std::size_t b = 0; b < kLatencyBuckets; ++b) {
    const double le = kLatencyBucketUpperUs[b];
    histogram.push_back({{"le_us", b + 1 == kLatencyBuckets ? json(nullptr) : json(le)}, {"count", t.loop.latency_histogram[b]}});
  }
  return {
      {"seq", t.seq},
      {"time_s", t.time_s},
      {"mode", ModeName(t.mode)},
      {"reason", NullableString(ReasonName(t.reason))},
      {"estop", t.estop},
      {"command",
       {{"kind", kind},
        {"frame", t.command_frame == Frame::kWorld ? "world" : "body"},
        {"twist", {{"vx", t.command_twist[1]}, {"vy", t.command_twist[2]}, {"wz", t.command_twist[0]}}},
        {"age_s", t.command_age_s}}},
      {"twist", TwistToJson(t.twist)},
      {"saturation",
       {{"scale", t.saturation_scale},
        {"limiting_wheel",
         t.limiting_wheel >= 0 && static_cast<std::size_t>(t.limiting_wheel) < kin.wheel_count()
             ? json(kin.wheels()[static_cast<std::size_t>(t.limiting_wheel)].name)
             : json(nullptr)}}},
      {"wheels", wheels},
      {"measured_twist", TwistToJson(t.measured_twist)},
      {"pose", {{"x", t.pose.x_m}, {"y", t.pose.y_m}, {"theta", t.pose.theta_rad}}},
      {"odometry_source", t.odometry_source == OdometrySource::kWheelPositions ? "wheel_positions" : "wheel_speeds"},
      {"fault_reset_pending", t.fault_reset_pending},
      {"loop",
       {{"rate_hz", t.loop.rate_hz},
        {"cycles", t.loop.cycles},
        {"overruns", t.loop.overruns},
        {"realtime", t.loop.realtime},
        {"latency_us", Latency(t.loop.latency_window)},
        {"latency_total_us", Latency(t.loop.latency_total)},
        {"latency_histogram_us", histogram},
        {"compute_us", {{"last", t.loop.compute_us_last}, {"max", t.loop.compute_us_max}}}}},
      {"backend", {{"kind", std::string(backend_kind)}, {"ok", t.backend_ok}}},
      {"plan", PlanToJson(t)},
  };
}

}  // namespace mecanumd::server
