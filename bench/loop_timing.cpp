// loop_timing: runs the ControlLoop in real time on the simulated drive and
// prints its wake-up latency (actual wake minus intended deadline) in one
// parseable line, optionally with the histogram in cyclictest's -h format so
// bench/loop_vs_cyclictest.sh can merge rounds and compare like with like.
//
//   loop_timing [--config FILE] [--rate HZ] [--seconds S] [--priority P]
//               [--cpu N] [--histogram FILE]
//
// Output: loop_timing rate_hz=1000 seconds=10 cycles=9999 overruns=0
//         realtime=1 p50_us=3 p99_us=9 max_us=41.7 compute_max_us=12.3
// Percentiles are whole microseconds (the lower edge of the 1 us bin), the
// convention of cyclictest's histogram.

#include "core/config/config_json.hpp"
#include "core/drive/drive_factory.hpp"
#include "core/loop/control_loop.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace {

struct Options {
  std::string config{std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json"};
  double rate_hz{1000.0};
  double seconds{10.0};
  int priority{80};
  std::optional<int> cpu;
  std::string histogram_path;
};

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--config") {
      o.config = value();
    } else if (arg == "--rate") {
      o.rate_hz = std::stod(value());
    } else if (arg == "--seconds") {
      o.seconds = std::stod(value());
    } else if (arg == "--priority") {
      o.priority = std::stoi(value());
    } else if (arg == "--cpu") {
      o.cpu = std::stoi(value());
    } else if (arg == "--histogram") {
      o.histogram_path = value();
    } else {
      throw std::invalid_argument("unknown option " + arg +
                                  " (known: --config --rate --seconds --priority --cpu --histogram)");
    }
  }
  return o;
}

// Smallest bin whose cumulative count reaches ceil(p n).
double Percentile(const std::vector<mecanumd::LatencyBin>& bins, std::uint64_t total, double p) {
  if (total == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(total)));
  std::uint64_t sum = 0;
  for (const auto& b : bins) {
    sum += b.count;
    if (sum >= rank) return b.lower_us;
  }
  return bins.back().lower_us;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    using namespace mecanumd;
    const Options o = Parse(argc, argv);
    RobotConfig config = LoadConfigFile(o.config);
    config.loop.rate_hz = o.rate_hz;
    config.loop.realtime.enabled = true;
    config.loop.realtime.priority = o.priority;
    config.loop.realtime.cpu = o.cpu;

    ControlLoop loop(config, MakeDrive(config));
    loop.Start();
    const RealtimeReport report = loop.RunThread();
    if (!report.warning.empty()) std::fprintf(stderr, "warning: %s\n", report.warning.c_str());

    // Keep a twist alive so every cycle does the full work (IK, limits, FK, odometry).
    Command twist;
    twist.kind = CommandKind::kTwist;
    twist.twist = {0.3, 0.4, 0.2};
    const auto start = std::chrono::steady_clock::now();
    const auto duration = std::chrono::duration<double>(o.seconds);
    while (std::chrono::steady_clock::now() - start < duration) {
      (void)loop.TrySubmit(twist);
      while (loop.TryPopEvent()) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    loop.Shutdown();
    const Telemetry t = loop.ReadTelemetry();  // the last snapshot, shutdown ramp included

    const std::vector<LatencyBin> bins = loop.LatencyHistogram();
    std::uint64_t total = 0;
    for (const auto& b : bins) total += b.count;
    const double p50 = Percentile(bins, total, 0.50);
    const double p99 = Percentile(bins, total, 0.99);
    std::printf(
        "loop_timing rate_hz=%.0f seconds=%.1f cycles=%llu overruns=%llu realtime=%d p50_us=%.0f p99_us=%.0f "
        "max_us=%.1f compute_max_us=%.1f\n",
        o.rate_hz, o.seconds, static_cast<unsigned long long>(total), static_cast<unsigned long long>(t.loop.overruns),
        report.sched_fifo ? 1 : 0, p50, p99, t.loop.latency_total.max_us, t.loop.compute_us_max);

    if (!o.histogram_path.empty()) {
      std::ofstream out(o.histogram_path);
      if (!out) throw std::runtime_error("cannot write " + o.histogram_path);
      out << "# Histogram (loop_timing; cyclictest -h format: latency_us count)\n";
      char line[64];
      for (const auto& b : bins) {
        std::snprintf(line, sizeof line, "%06.0f %06llu\n", b.lower_us, static_cast<unsigned long long>(b.count));
        out << line;
      }
      std::snprintf(line, sizeof line, "# Total: %09llu\n", static_cast<unsigned long long>(total));
      out << line;
      std::snprintf(line, sizeof line, "# Max Latencies: %05.0f\n", std::ceil(t.loop.latency_total.max_us));
      out << line;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "loop_timing: %s\n", e.what());
    return 1;
  }
}
