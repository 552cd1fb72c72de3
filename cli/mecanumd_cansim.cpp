// mecanumd-cansim: emulates the drives a SocketCAN config describes (ODrive
// CAN Simple or CiA 402 nodes, one per wheel) on a real CAN interface such as
// vcan0, so that mecanumd runs end to end on the SocketCAN backend without
// hardware. The nodes implement their protocol's state machine, feedback and
// the drive-side watchdog (they stop when mecanumd goes silent).
//
//   mecanumd-cansim --config config/socketcan_odrive.json [--interface vcan0]
//                   [--watchdog-s S] [--status-s S]

#include "core/config/config_json.hpp"
#include "core/drive/can/sim/sim_from_config.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

int Usage(const char* why) {
  std::fprintf(stderr,
               "mecanumd-cansim: %s\n"
               "usage: mecanumd-cansim --config FILE [--interface IFACE] [--watchdog-s S] [--status-s S]\n"
               "  --config FILE     a mecanumd config with drive.kind \"socketcan\"\n"
               "  --interface IFACE the CAN interface (default: the config's drive.socketcan.interface)\n"
               "  --watchdog-s S    ODrive axis watchdog timeout (default: drive_watchdog_s; 0 = off)\n"
               "  --status-s S      print the nodes' state every S seconds (default 1; 0 = never)\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  std::string interface;
  double watchdog_s = -1.0;
  double status_s = 1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        Usage((std::string(name) + " needs a value").c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--config") config_path = value("--config");
    else if (a == "--interface") interface = value("--interface");
    else if (a == "--watchdog-s") watchdog_s = std::strtod(value("--watchdog-s"), nullptr);
    else if (a == "--status-s") status_s = std::strtod(value("--status-s"), nullptr);
    else if (a == "--help" || a == "-h") return Usage("emulates CAN drives"), 0;
    else return Usage(("unknown argument " + a).c_str());
  }
  if (config_path.empty()) return Usage("--config is required");
  mecanumd::RobotConfig config;
  try {
    config = mecanumd::LoadConfigFile(config_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mecanumd-cansim: %s\n", e.what());
    return 1;
  }
  if (config.drive.kind != "socketcan") {
    std::fprintf(stderr, "mecanumd-cansim: %s: /drive/kind: must be \"socketcan\" (got \"%s\")\n", config_path.c_str(),
                 config.drive.kind.c_str());
    return 1;
  }
  if (interface.empty()) interface = config.drive.socketcan.interface;
  try {
    mecanumd::can::sim::SimBus bus(mecanumd::can::CanSocket::OpenInterface(interface));
    mecanumd::can::sim::SimBusOptions options;
    options.odrive_watchdog_s = watchdog_s;
    mecanumd::can::sim::AddNodesFromConfig(config, bus, options);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    const bool odrive = config.drive.socketcan.protocol == mecanumd::CanProtocol::kOdrive;
    std::printf("mecanumd-cansim: %zu %s node(s) on %s; Ctrl-C to stop\n", bus.node_count(),
                odrive ? "ODrive CAN Simple" : "CiA 402", interface.c_str());
    std::fflush(stdout);
    bus.RunThread(0.001);
    double since_status = 0.0;
    while (g_stop == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      since_status += 0.1;
      if (status_s > 0.0 && since_status >= status_s) {
        since_status = 0.0;
        bus.With([](mecanumd::can::sim::SimBus& b) {
          for (std::size_t i = 0; i < b.node_count(); ++i) {
            const auto& n = b.node(i);
            std::printf("node %u: %s, %+.3f turns/s, %.3f turns%s\n", n.node_id(), n.enabled() ? "enabled" : "disabled",
                        n.velocity_turns_s(), n.position_turns(), n.watchdog_tripped ? ", watchdog tripped" : "");
          }
        });
        std::fflush(stdout);
      }
    }
    bus.StopThread();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mecanumd-cansim: %s\n", e.what());
    return 1;
  }
  return 0;
}
