// mecanumd: the control loop on its drive, behind the REST and WebSocket API.
// Start-up order: config -> drive -> loop thread -> event logger -> servers;
// shutdown on SIGINT/SIGTERM in reverse, the loop last (it ramps the wheels
// to zero and stops the drive).

#include "core/config/config_json.hpp"
#include "core/drive/drive_factory.hpp"
#include "core/loop/control_loop.hpp"
#include "core/loop/event_logger.hpp"
#include "server/command_service.hpp"
#include "server/config_store.hpp"
#include "server/edge/edge_policy.hpp"
#include "server/fleet/fleet_service.hpp"
#include "server/http/http_server.hpp"
#include "server/options.hpp"
#if MECANUMD_HAVE_WS
#include "server/ws/ws_server.hpp"
#endif

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <pthread.h>
#include <sys/resource.h>
#include <thread>

namespace {

using namespace mecanumd;
using namespace mecanumd::server;

// Every thread started after this inherits the mask, so SIGINT/SIGTERM reach
// only the main thread's sigwait, never a loop or server thread.
sigset_t BlockShutdownSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  return set;
}

// Every HTTP and WebSocket connection is a descriptor; the soft limit is
// often 1024 while the hard one allows far more. The HTTP edge caps its own
// connections, so this only keeps other parts (WebSocket clients, drives,
// logs) from running out first.
void RaiseOpenFilesLimit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
  if (limit.rlim_cur >= limit.rlim_max) {
    spdlog::info("open files limit {}", static_cast<unsigned long long>(limit.rlim_cur));
    return;
  }
  const rlim_t before = limit.rlim_cur;
  limit.rlim_cur = limit.rlim_max;
  if (setrlimit(RLIMIT_NOFILE, &limit) == 0) {
    spdlog::info("open files limit raised from {} to {}", static_cast<unsigned long long>(before),
                 static_cast<unsigned long long>(limit.rlim_max));
  } else {
    spdlog::warn("open files limit stays {}: cannot raise it to {}: {}", static_cast<unsigned long long>(before),
                 static_cast<unsigned long long>(limit.rlim_max), std::strerror(errno));
  }
}

std::string HostForLog(const std::string& address) { return address.find(':') != std::string::npos ? "[" + address + "]" : address; }

int Serve(const RobotConfig& config, const sigset_t& signals, const std::optional<std::string>& mqtt_password,
          can::CanSocket can_socket) {
  ControlLoop loop(config, MakeDrive(config, std::move(can_socket)));
  loop.Start();
  const RealtimeReport realtime = loop.RunThread();
  if (!realtime.warning.empty()) spdlog::warn("real-time: {}", realtime.warning);
  spdlog::info("loop {} Hz, {}, memory {}", config.loop.rate_hz,
               realtime.sched_fifo ? "SCHED_FIFO priority " + std::to_string(config.loop.realtime.priority) : std::string("normal priority"),
               realtime.memory_locked ? fmt::format("locked ({:.1f} MiB mapped at start-up; later allocations are not locked)",
                                                    static_cast<double>(realtime.locked_bytes) / (1024.0 * 1024.0))
                                      : std::string("not locked"));
  EventLogger events(loop);

  ConfigStore store(config);
  CommandService commands(loop, store);
  // One Host/Origin policy for REST and the WebSocket; the HTTP port is set
  // again once bound (--port 0).
  EdgePolicy edge = EdgePolicy::ForThisMachine(config.server.allowed_hosts, config.server.allowed_origins, config.server.port);
  int exit_code = 0;
  // VDA 5050 (off by default): drives orders through `commands` like any client.
  std::unique_ptr<FleetService> fleet;
  try {
    if (config.fleet.enabled) fleet = std::make_unique<FleetService>(config, loop, commands, store, mqtt_password);
    HttpServerOptions http_options;
    http_options.bind = config.server.bind;
    http_options.port = config.server.port;
    http_options.ws_port = config.server.ws_port;
    http_options.token = config.server.token;
    http_options.protect_reads = config.server.protect_reads;
    http_options.web_root = config.server.web_root;
    http_options.edge = &edge;
    http_options.fleet_status = [&fleet] { return fleet ? fleet->Status() : nlohmann::json{{"enabled", false}}; };
#if MECANUMD_HAVE_WS
    WsServerOptions ws_options;
    ws_options.bind = config.server.bind;
    ws_options.port = config.server.ws_port;
    ws_options.token = config.server.token;
    ws_options.limits = config.websocket;
    ws_options.edge = &edge;
    WsServer ws(ws_options, loop, commands, store);
    http_options.ws_stats = [&ws] { return ws.stats(); };
#endif
    HttpServer http(http_options, loop, commands, store);
    http.Bind();
    edge.SetHttpPort(http.port());
    int ws_port = 0;
#if MECANUMD_HAVE_WS
    ws.Start();
    ws_port = ws.port();
#else
    spdlog::warn("built without the WebSocket server; ws= in the next line is 0");
#endif
    http.SetWsPort(ws_port);
    store.SetBoundPorts(http.port(), ws_port);
    std::thread http_thread([&http] { http.Run(); });
    // Scripts and tests parse this line, so it is printed whatever the log level.
    const std::string listening = fmt::format("listening http={}:{} ws={}:{} backend={} config={}", HostForLog(config.server.bind),
                                              http.port(), HostForLog(config.server.bind), ws_port, loop.backend_kind(), config.name);
    if (spdlog::should_log(spdlog::level::info)) {
      spdlog::info("{}", listening);
    } else {
      std::printf("%s\n", listening.c_str());
      std::fflush(stdout);
    }
    if (!config.server.token) spdlog::info("no API token set: commands are open to anyone who can reach the port");
    if (fleet) fleet->Start();

    int signal_number = 0;
    sigwait(&signals, &signal_number);
    spdlog::info("received {}, shutting down", strsignal(signal_number));
    if (fleet) fleet->Stop();  // OFFLINE (retained) while the loop still stands
    http.Stop();
    http_thread.join();
#if MECANUMD_HAVE_WS
    ws.Stop();
#endif
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    std::fprintf(stderr, "mecanumd: %s\n", e.what());
    exit_code = 1;
  }
  if (!loop.Shutdown()) spdlog::warn("the drive did not confirm the stop in time");
  events.Stop();
  // The wheels as the loop left them: what an operator (and the fault tests)
  // read to know the robot was brought to zero before the process ended.
  const Telemetry last = loop.ReadTelemetry();
  double commanded = 0.0;
  double measured = 0.0;
  for (std::size_t i = 0; i < last.wheel_count; ++i) {
    commanded = std::max(commanded, std::abs(last.wheels[i].command_rad_s));
    measured = std::max(measured, std::abs(last.wheels[i].measured_rad_s));
  }
  spdlog::info("stopped: wheels commanded {:.6g} rad/s and measured {:.6g} rad/s at most, at loop time {:.3f} s", commanded,
               measured, last.time_s);
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  try {
    options = ParseOptions(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const OptionsError& e) {
    std::fprintf(stderr, "mecanumd: %s\n", e.what());
    return 2;
  }
  if (options.help) {
    std::fputs(Usage().c_str(), stdout);
    return 0;
  }
  if (options.version) {
    std::printf("mecanumd %s\n", MECANUMD_VERSION);
    return 0;
  }

  RobotConfig config;
  std::optional<std::string> mqtt_password;
  can::CanSocket can_socket;
  try {
    config = LoadConfigFile(options.config_path);
    const Environment env = ReadEnvironment();
    config = ApplyOptions(std::move(config), options, env);
    if (config.fleet.enabled) mqtt_password = FleetPassword(config.fleet, env);
    if (options.can_fd) {
      if (config.drive.kind != "socketcan") {
        throw OptionsError("--can-fd: needs a socketcan drive, but /drive/kind is \"" + config.drive.kind + "\" in " + options.config_path);
      }
      try {
        can_socket = can::CanSocket::Adopt(*options.can_fd);
      } catch (const std::runtime_error& e) {
        throw OptionsError(std::string("--can-fd: ") + e.what());
      }
    }
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "mecanumd: %s\n", e.what());
    return 1;
  } catch (const OptionsError& e) {
    std::fprintf(stderr, "mecanumd: %s\n", e.what());
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(config.server.log_level));
  spdlog::flush_on(spdlog::level::info);
  RaiseOpenFilesLimit();

  const sigset_t signals = BlockShutdownSignals();
  try {
    return Serve(config, signals, mqtt_password, std::move(can_socket));
  } catch (const std::exception& e) {
    // Drive or loop start-up failed before anything was served.
    std::fprintf(stderr, "mecanumd: %s\n", e.what());
    return 1;
  }
}
