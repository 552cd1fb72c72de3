#pragma once
// WebSocket endpoint /api/v1/ws (Boost.Beast), on its own port. Telemetry is
// sampled from ControlLoop::ReadTelemetry at each subscriber's rate; commands go
// through CommandService, the same path as REST.

#include "core/config/robot_config.hpp"
#include "server/command_service.hpp"
#include "server/config_store.hpp"
#include "server/edge/edge_policy.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace mecanumd {
class ControlLoop;
}

namespace mecanumd::server {

struct WsServerOptions {
  std::string bind{"127.0.0.1"};
  int port{8081};                       ///< 0: pick a free port (see port())
  std::optional<std::string> token;     ///< required for the upgrade when set
  WebSocketSettings limits;
  /// The Host and Origin checks of the upgrade (must outlive the server); null: none.
  const EdgePolicy* edge{nullptr};
};

/// Counters for /metrics.
struct WsStats {
  std::uint64_t clients{0};
  std::uint64_t telemetry_sent{0};
  std::uint64_t telemetry_dropped{0};
  std::uint64_t clients_closed_backpressure{0};
  std::uint64_t messages_rate_limited{0};   ///< messages refused by the per-client command budget
  std::uint64_t upgrades_refused_busy{0};   ///< connections closed because too many upgrades were pending
};

class WsServer {
 public:
  WsServer(WsServerOptions options, ControlLoop& loop, CommandService& commands, ConfigStore& config);
  ~WsServer();
  /// Binds and starts the I/O threads. Throws std::runtime_error naming the address if it cannot bind.
  void Start();
  /// Closes every client and stops the threads.
  void Stop();
  [[nodiscard]] int port() const;
  [[nodiscard]] WsStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mecanumd::server
