#pragma once
// A real WebSocket client for the tests and the benchmark (Boost.Beast, kept
// in ws_test_client.cpp so test files do not compile Beast). It runs its own
// I/O thread, records every message with its arrival time, and can act as a
// client that never reads (a tiny SO_RCVBUF and no reads: its TCP window fills).

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mecanumd::test {

using Clock = std::chrono::steady_clock;

struct WsMessage {
  std::string text;
  bool binary{false};
  Clock::time_point received;
};

struct WsClientOptions {
  std::string host{"127.0.0.1"};
  std::string target{"/api/v1/ws"};
  std::optional<std::string> bearer;  ///< sent as "Authorization: Bearer <token>"
  std::optional<std::string> origin;  ///< sent as "Origin: <origin>" (what a browser page sends)
  std::optional<std::string> host_header;  ///< overrides the Host header (DNS-rebinding tests)
  int rcvbuf_bytes{0};                ///< > 0: SO_RCVBUF before connecting
  bool read{true};                    ///< false: never read after the handshake
  bool keep_messages{true};           ///< false: count telemetry only (benchmark)
  std::chrono::milliseconds timeout{5000};
};

class WsTestClient {
 public:
  WsTestClient();
  ~WsTestClient();
  WsTestClient(const WsTestClient&) = delete;
  WsTestClient& operator=(const WsTestClient&) = delete;

  /// 101 when the upgrade succeeded, else the refusal's HTTP status (0: no HTTP answer).
  int Connect(int port, const WsClientOptions& options = {});
  /// The body of a refused upgrade.
  [[nodiscard]] std::string refusal_body() const;

  void Send(const std::string& text);
  void SendJson(const nlohmann::json& message) { Send(message.dump()); }
  void SendBinary(const std::string& data);

  /// The next message after the cursor (any type), parsed; nullopt on timeout.
  std::optional<nlohmann::json> Next(std::chrono::milliseconds timeout = std::chrono::milliseconds(2000));
  /// The next message of `type`, skipping others (telemetry, ...).
  std::optional<nlohmann::json> NextOfType(std::string_view type,
                                           std::chrono::milliseconds timeout = std::chrono::milliseconds(2000));
  /// The next message that is not telemetry.
  std::optional<nlohmann::json> NextReply(std::chrono::milliseconds timeout = std::chrono::milliseconds(2000));

  /// Telemetry messages received in [from, to).
  [[nodiscard]] std::size_t CountTelemetry(Clock::time_point from, Clock::time_point to) const;
  /// Waits `settle`, then returns the telemetry messages per second received over the next `window`.
  [[nodiscard]] double MeasureTelemetryRate(std::chrono::milliseconds settle, std::chrono::milliseconds window) const;
  [[nodiscard]] std::size_t telemetry_count() const;
  /// Every message received so far (with keep_messages).
  [[nodiscard]] std::vector<WsMessage> Messages() const;

  /// Waits for the connection to end; the close code the server sent, or 0
  /// if the TCP connection ended without a close frame. nullopt: still open.
  std::optional<int> WaitClosed(std::chrono::milliseconds timeout);
  [[nodiscard]] bool closed() const;
  /// Starts reading (for a client created with read = false).
  void StartReading();
  /// Closing handshake (code 1000), then waits for the end.
  void Close();
  /// Drops the TCP connection without a closing handshake.
  void Abort();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Set of keys of a JSON value, recursively: objects by key, arrays by their
/// first element ("wheels[]"), as sorted "a/b/c" paths.
[[nodiscard]] std::vector<std::string> KeyPaths(const nlohmann::json& value);

}  // namespace mecanumd::test
