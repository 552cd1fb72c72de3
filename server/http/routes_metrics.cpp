// GET /metrics: Prometheus text exposition format 0.0.4. Units are SI
// (seconds), per Prometheus convention; the state's microseconds are converted here.

#include "core/loop/control_loop.hpp"
#include "server/http/routes.hpp"
#include "server/telemetry_json.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <iterator>
#include <tuple>

namespace mecanumd::server {

namespace {

constexpr double kUsPerSecond = 1e6;

// Microseconds to seconds by division, not by multiplying with 1e-6 (which is
// not exact in binary): 5 us is then 5e-06, the shortest form a reader (and
// promtool) expects for a bucket bound, not 4.9999999999999996e-06.
double Seconds(double us) { return us / kUsPerSecond; }

// Label values: escape backslash, quote and newline (exposition format rules).
std::string Label(std::string_view value) {
  std::string out;
  for (char c : value) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

class Exposition {
 public:
  void Family(std::string_view name, std::string_view type, std::string_view help) {
    fmt::format_to(std::back_inserter(text_), "# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
  }
  void Sample(std::string_view name, std::string_view labels, double value) {
    // The exposition format spells non-finite values NaN, +Inf and -Inf (fmt: nan, inf).
    const std::string text = std::isnan(value) ? "NaN" : std::isinf(value) ? (value > 0 ? "+Inf" : "-Inf") : fmt::format("{}", value);
    if (labels.empty()) fmt::format_to(std::back_inserter(text_), "{} {}\n", name, text);
    else fmt::format_to(std::back_inserter(text_), "{}{{{}}} {}\n", name, labels, text);
  }
  void Sample(std::string_view name, std::string_view labels, std::uint64_t value) {
    if (labels.empty()) fmt::format_to(std::back_inserter(text_), "{} {}\n", name, value);
    else fmt::format_to(std::back_inserter(text_), "{}{{{}}} {}\n", name, labels, value);
  }
  [[nodiscard]] const std::string& text() const { return text_; }

 private:
  std::string text_;
};

void LoopMetrics(Exposition& out, const Telemetry& t) {
  out.Family("mecanumd_loop_cycles_total", "counter", "Control loop cycles run since start.");
  out.Sample("mecanumd_loop_cycles_total", "", t.loop.cycles);
  out.Family("mecanumd_loop_overruns_total", "counter", "Control loop deadlines missed since start.");
  out.Sample("mecanumd_loop_overruns_total", "", t.loop.overruns);
  out.Family("mecanumd_loop_rate_hertz", "gauge", "Configured control loop rate.");
  out.Sample("mecanumd_loop_rate_hertz", "", t.loop.rate_hz);
  out.Family("mecanumd_loop_realtime", "gauge", "1 if the loop thread runs SCHED_FIFO.");
  out.Sample("mecanumd_loop_realtime", "", t.loop.realtime ? 1.0 : 0.0);

  // The loop's percentiles are gauges of their own: a "quantile" label belongs
  // to a summary, which would need a _sum and _count per window.
  const std::array<std::pair<const char*, const LatencySummary*>, 2> windows{{{"1s", &t.loop.latency_window}, {"total", &t.loop.latency_total}}};
  const std::array<std::tuple<const char*, const char*, double LatencySummary::*>, 3> stats{{
      {"mecanumd_loop_wakeup_latency_p50_seconds", "median", &LatencySummary::p50_us},
      {"mecanumd_loop_wakeup_latency_p99_seconds", "99th percentile", &LatencySummary::p99_us},
      {"mecanumd_loop_wakeup_latency_max_seconds", "maximum", &LatencySummary::max_us},
  }};
  for (const auto& [name, what, member] : stats) {
    out.Family(name, "gauge",
               fmt::format("Loop wake-up latency (actual minus scheduled wake-up), {}; window=1s is the last second, window=total since start.",
                           what));
    for (const auto& [window, l] : windows) out.Sample(name, fmt::format("window=\"{}\"", window), Seconds(l->*member));
  }

  // Cumulative buckets from the per-bucket counts; the last bucket is +Inf.
  out.Family("mecanumd_loop_wakeup_latency_seconds", "histogram", "Loop wake-up latency since start.");
  std::uint64_t cumulative = 0;
  for (std::size_t b = 0; b < kLatencyBuckets; ++b) {
    cumulative += t.loop.latency_histogram[b];
    const std::string le = b + 1 == kLatencyBuckets ? "+Inf" : fmt::format("{}", Seconds(kLatencyBucketUpperUs[b]));
    out.Sample("mecanumd_loop_wakeup_latency_seconds_bucket", fmt::format("le=\"{}\"", le), cumulative);
  }
  out.Sample("mecanumd_loop_wakeup_latency_seconds_sum", "", Seconds(t.loop.latency_sum_us));
  out.Sample("mecanumd_loop_wakeup_latency_seconds_count", "", cumulative);

  out.Family("mecanumd_loop_compute_seconds", "gauge", "Compute time of one cycle (stat=last or max since start).");
  out.Sample("mecanumd_loop_compute_seconds", "stat=\"last\"", Seconds(t.loop.compute_us_last));
  out.Sample("mecanumd_loop_compute_seconds", "stat=\"max\"", Seconds(t.loop.compute_us_max));
}

void RobotMetrics(Exposition& out, const Telemetry& t, const ChassisKinematics& kinematics) {
  out.Family("mecanumd_mode", "gauge", "1 for the loop's current mode, 0 for the others.");
  for (Mode m : {Mode::kIdle, Mode::kMoving, Mode::kStopping, Mode::kEStop, Mode::kFault}) {
    out.Sample("mecanumd_mode", fmt::format("mode=\"{}\"", ModeName(m)), t.mode == m ? 1.0 : 0.0);
  }
  out.Family("mecanumd_estop", "gauge", "1 while the e-stop is latched.");
  out.Sample("mecanumd_estop", "", t.estop ? 1.0 : 0.0);
  out.Family("mecanumd_backend_ok", "gauge", "1 while the drive reports healthy.");
  out.Sample("mecanumd_backend_ok", "", t.backend_ok ? 1.0 : 0.0);
  out.Family("mecanumd_saturation_scale", "gauge", "Uniform scale k applied to the commanded twist (1 = not saturated).");
  out.Sample("mecanumd_saturation_scale", "", t.saturation_scale);
  out.Family("mecanumd_rejected_commands_total", "counter", "Motion commands the loop refused (e-stop or fault).");
  out.Sample("mecanumd_rejected_commands_total", "", t.rejected_commands);

  out.Family("mecanumd_wheel_speed_radians_per_second", "gauge", "Signed wheel speed: kind=command (sent to the drive) or measured.");
  for (std::size_t i = 0; i < t.wheel_count && i < kinematics.wheel_count(); ++i) {
    const std::string wheel = Label(kinematics.wheels()[i].name);
    out.Sample("mecanumd_wheel_speed_radians_per_second", fmt::format("wheel=\"{}\",kind=\"command\"", wheel), t.wheels[i].command_rad_s);
    out.Sample("mecanumd_wheel_speed_radians_per_second", fmt::format("wheel=\"{}\",kind=\"measured\"", wheel), t.wheels[i].measured_rad_s);
  }
}

void HttpCounts(Exposition& out, const HttpMetrics& metrics) {
  out.Family("mecanumd_http_requests_total", "counter", "HTTP requests answered, by route pattern, method and status.");
  for (const auto& row : metrics.Snapshot()) {
    out.Sample("mecanumd_http_requests_total",
               fmt::format("route=\"{}\",method=\"{}\",status=\"{}\"", Label(row.route), row.method, row.status), row.count);
  }
}

void HttpEdgeMetrics(Exposition& out, const HttpEdgeStats& s) {
  out.Family("mecanumd_http_connections", "gauge", "Open HTTP connections.");
  out.Sample("mecanumd_http_connections", "", s.connections_open);
  out.Family("mecanumd_http_connections_accepted_total", "counter", "HTTP connections accepted since start.");
  out.Sample("mecanumd_http_connections_accepted_total", "", s.connections_accepted);
  out.Family("mecanumd_http_connections_evicted_total", "counter",
             "HTTP connections closed at the connection cap because they had waited longest for their request.");
  out.Sample("mecanumd_http_connections_evicted_total", "", s.connections_evicted);
  out.Family("mecanumd_http_refused_total", "counter", "Requests or connections the HTTP edge refused before any route ran, by reason.");
  for (std::size_t i = 0; i < s.refused.size(); ++i) {
    out.Sample("mecanumd_http_refused_total", fmt::format("reason=\"{}\"", kEdgeRefusalNames[i]), s.refused[i]);
  }
  out.Family("mecanumd_http_timeouts_total", "counter", "HTTP connections closed by a deadline: kind=request (408), idle, write.");
  for (std::size_t i = 0; i < s.timeouts.size(); ++i) {
    out.Sample("mecanumd_http_timeouts_total", fmt::format("kind=\"{}\"", kEdgeTimeoutNames[i]), s.timeouts[i]);
  }
}

void WsMetrics(Exposition& out, const WsStats& s) {
  out.Family("mecanumd_websocket_clients", "gauge", "Connected WebSocket clients.");
  out.Sample("mecanumd_websocket_clients", "", s.clients);
  out.Family("mecanumd_websocket_telemetry_sent_total", "counter", "Telemetry messages sent to WebSocket clients.");
  out.Sample("mecanumd_websocket_telemetry_sent_total", "", s.telemetry_sent);
  out.Family("mecanumd_websocket_telemetry_dropped_total", "counter", "Telemetry messages dropped for slow WebSocket clients.");
  out.Sample("mecanumd_websocket_telemetry_dropped_total", "", s.telemetry_dropped);
  out.Family("mecanumd_websocket_clients_closed_backpressure_total", "counter", "WebSocket clients closed because they fell behind.");
  out.Sample("mecanumd_websocket_clients_closed_backpressure_total", "", s.clients_closed_backpressure);
  out.Family("mecanumd_websocket_messages_rate_limited_total", "counter",
             "WebSocket messages refused because the client exceeded websocket.max_commands_per_s.");
  out.Sample("mecanumd_websocket_messages_rate_limited_total", "", s.messages_rate_limited);
  out.Family("mecanumd_websocket_upgrades_refused_busy_total", "counter",
             "WebSocket connections closed at once because too many upgrades were pending.");
  out.Sample("mecanumd_websocket_upgrades_refused_busy_total", "", s.upgrades_refused_busy);
}

}  // namespace

void RegisterMetricsRoutes(Router& router, const RouteContext& ctx) {
  router.Get("/metrics", [&ctx](const HttpRequest&, httplib::Response& res) {
    Exposition out;
    const Telemetry t = ctx.loop.ReadTelemetry();
    LoopMetrics(out, t);
    RobotMetrics(out, t, *ctx.config.kinematics());
    HttpCounts(out, ctx.metrics);
    HttpEdgeMetrics(out, ctx.metrics.EdgeSnapshot());
    WsMetrics(out, ctx.options.ws_stats ? ctx.options.ws_stats() : WsStats{});
    res.status = 200;
    res.set_content(out.text(), "text/plain; version=0.0.4; charset=utf-8");
  });
}

}  // namespace mecanumd::server
