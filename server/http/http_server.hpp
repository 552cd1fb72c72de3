#pragma once
// The REST server (cpp-httplib): set-up, error replies, access log and request
// counting. The routes themselves live in routes_*.cpp, one file per resource.

#include "server/command_service.hpp"
#include "server/config_store.hpp"
#include "server/edge/edge_policy.hpp"
#include "server/ws/ws_server.hpp"

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace mecanumd {
class ControlLoop;
}

namespace mecanumd::server {

/// Largest request body accepted; bigger ones are answered 413.
inline constexpr std::size_t kMaxBodyBytes = 64 * 1024;

struct HttpServerOptions {
  std::string bind{"127.0.0.1"};
  int port{8080};                     ///< 0: pick a free port (see port())
  int ws_port{8081};                  ///< reported in /api/v1/info's websocket_url
  std::optional<std::string> token;   ///< bearer token for writes (and reads with protect_reads)
  bool protect_reads{false};
  std::string web_root{"web"};        ///< the dashboard's files, served at /
  /// The Host and Origin checks (must outlive the server); null: no checks.
  const EdgePolicy* edge{nullptr};
  /// WebSocket counters for /metrics; empty when there is no WebSocket server.
  std::function<WsStats()> ws_stats;
  /// GET /api/v1/fleet (the VDA 5050 adapter's status); empty: {"enabled": false}.
  std::function<nlohmann::json()> fleet_status;
};

class HttpServer {
 public:
  HttpServer(HttpServerOptions options, ControlLoop& loop, CommandService& commands, ConfigStore& config);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds the listening socket. Throws std::runtime_error naming the address if it cannot.
  void Bind();
  /// The bound port (after Bind).
  [[nodiscard]] int port() const;
  /// Serves until Stop(); call from one thread after Bind().
  void Run();
  /// Stops accepting and returns Run(); any thread.
  void Stop();
  /// Informs /api/v1/info of the WebSocket port actually bound.
  void SetWsPort(int ws_port);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mecanumd::server
