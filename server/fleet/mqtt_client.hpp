#pragma once
// A small MQTT client on libmosquitto for the VDA 5050 adapter. libmosquitto's
// own network thread (mosquitto_loop_start) does the I/O, the keepalive and
// the reconnects with exponential backoff; received messages wait in a
// bounded inbox that the fleet thread drains. Nothing here touches the
// control loop.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

struct mosquitto;
struct mosquitto_message;

namespace mecanumd::server {

/// mqtt://host[:port] (1883) or mqtts://host[:port] (8883).
struct BrokerAddress {
  std::string host;
  int port{1883};
  bool tls{false};
};
/// Throws std::invalid_argument naming the rule.
[[nodiscard]] BrokerAddress ParseBrokerUrl(const std::string& url);

struct MqttOptions {
  BrokerAddress broker;
  std::string client_id;
  std::optional<std::string> username;
  std::optional<std::string> password;
  std::string ca_file, cert_file, key_file;  ///< TLS (mqtts): CA to verify the broker; client certificate and key (optional)
  int keepalive_s{10};
  int reconnect_min_s{1};
  int reconnect_max_s{30};
  /// Last will (retained, QoS 1): sent by the broker if the connection breaks.
  std::string will_topic;
  std::string will_payload;
  std::vector<std::string> subscriptions;  ///< subscribed (QoS 0) on every (re)connect
  std::size_t inbox_capacity{64};
  /// A longer payload is kept only to this length + 1, so the parser still
  /// sees that it was too long without the inbox holding it whole.
  std::size_t max_payload_bytes{256 * 1024};
};

struct MqttMessage {
  std::string topic;
  std::string payload;
};

struct MqttStats {
  bool connected{false};
  std::uint64_t connects{0};
  std::uint64_t disconnects{0};
  std::uint64_t received{0};
  std::uint64_t dropped{0};  ///< inbox full
  std::uint64_t published{0};
  std::uint64_t publish_failed{0};
  std::string last_error;
};

class MqttClient {
 public:
  /// `on_connect` runs on libmosquitto's thread after each (re)connect, after
  /// the subscriptions (the adapter publishes ONLINE there).
  MqttClient(MqttOptions options, std::function<void()> on_connect);
  ~MqttClient();
  MqttClient(const MqttClient&) = delete;
  MqttClient& operator=(const MqttClient&) = delete;

  /// Starts the network thread and the first (asynchronous) connect. Does not wait for the broker.
  void Start();
  /// Publishes `final_payload` (retained, QoS 1) on `final_topic` if connected, waits for it briefly, disconnects cleanly (no will).
  void Stop(const std::string& final_topic, const std::string& final_payload);

  /// Queues a publish; false when not connected or the queue refused it.
  bool Publish(const std::string& topic, const std::string& payload, int qos, bool retain);
  /// Moves every waiting message out of the inbox.
  [[nodiscard]] std::vector<MqttMessage> Drain();
  [[nodiscard]] MqttStats stats() const;

 private:
  static void OnConnect(mosquitto* m, void* self, int rc);
  static void OnDisconnect(mosquitto* m, void* self, int rc);
  static void OnMessage(mosquitto* m, void* self, const mosquitto_message* msg);
  static void OnPublish(mosquitto* m, void* self, int mid);

  MqttOptions options_;
  std::function<void()> on_connect_;
  mosquitto* mosq_{nullptr};
  bool started_{false};
  mutable std::mutex mutex_;
  std::deque<MqttMessage> inbox_;
  MqttStats stats_;
  int final_mid_{-1};
  bool final_published_{false};
};

}  // namespace mecanumd::server
